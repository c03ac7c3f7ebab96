/* ocp_layout.c: where the Radau transcription puts each NLP variable and row (ocp.h "layout"). */
#include "hypoload/ocp.h"

void ocp_layout_init(OcpLayout *L, int N, int d, int nx, int nu, int np, int free_tf, int m_path) {
  L->N = N, L->d = d, L->nx = nx, L->nu = nu, L->np = np, L->free_tf = free_tf, L->m_path = m_path;
  L->var_per = nu + (d + 1) * nx;
  L->row_per = m_path + (d + 1) * nx;
}

int ocp_layout_n_vars(const OcpLayout *L) { return L->nx + L->N * L->var_per + L->np + (L->free_tf ? 1 : 0); }

int ocp_layout_n_interval_rows(const OcpLayout *L) { return L->N * L->row_per; }

int ocp_layout_path_row(const OcpLayout *L, int k, int r) { return k * L->row_per + r; }

int ocp_layout_boundary_row(const OcpLayout *L, int i) { return L->N * L->row_per + i; }

int ocp_layout_var(const OcpLayout *L, int z, OcpPlace *at) {
  if (z < 0 || z >= ocp_layout_n_vars(L)) return -1;
  if (z < L->nx) { /* X_00 */
    *at = (OcpPlace){OCP_VAR_X, 0, 0, z};
    return 0;
  }
  z -= L->nx;
  int k = z / L->var_per, r = z % L->var_per;
  if (k >= L->N) { /* after the intervals: p, then tf */
    int i = z - L->N * L->var_per;
    *at = i < L->np ? (OcpPlace){OCP_VAR_P, 0, 0, i} : (OcpPlace){OCP_VAR_TF, 0, 0, 0};
  } else if (r < L->nu) {
    *at = (OcpPlace){OCP_VAR_U, k, 0, r};
  } else { /* X_k1..X_kd, then X_{k+1,0} */
    int j = (r - L->nu) / L->nx + 1, i = (r - L->nu) % L->nx;
    *at = j > L->d ? (OcpPlace){OCP_VAR_X, k + 1, 0, i} : (OcpPlace){OCP_VAR_X, k, j, i};
  }
  return 0;
}

int ocp_layout_row(const OcpLayout *L, int g, int m_boundary, OcpPlace *at) {
  int nr = ocp_layout_n_interval_rows(L);
  if (g < 0 || g >= nr + m_boundary) return -1;
  if (g >= nr) {
    *at = (OcpPlace){OCP_ROW_BOUNDARY, 0, 0, g - nr};
    return 0;
  }
  int k = g / L->row_per, r = g % L->row_per;
  if (r < L->m_path) {
    *at = (OcpPlace){OCP_ROW_PATH, k, 0, r};
  } else {
    int c = r - L->m_path, j = c / L->nx;
    *at = j < L->d ? (OcpPlace){OCP_ROW_COLLOCATION, k, j + 1, c % L->nx} : (OcpPlace){OCP_ROW_CONTINUITY, k, 0, c % L->nx};
  }
  return 0;
}
