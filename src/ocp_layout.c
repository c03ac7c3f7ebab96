/* ocp_layout.c: where the Radau transcription puts each NLP variable and row (ocp.h "layout");
 * ocp_radau.c builds the NLP through these functions, so they are the one description. */
#include "hypoload/error.h"
#include "hypoload/ocp.h"
#include "ocp_impl.h"

void ocp_layout_init(OcpLayout *L, int N, int d, int nx, int nu, int np, int free_tf, int m_path) {
  L->N = N, L->d = d, L->nx = nx, L->nu = nu, L->np = np, L->free_tf = free_tf, L->m_path = m_path;
  L->var_per = nu + (d + 1) * nx;
  L->row_per = m_path + (d + 1) * nx;
}

int ocp_layout_of(const OcpProblem *O, OcpLayout *L) {
  if (!O->nlp) return HL_ERR_INPUT;
  *L = O->layout;
  return HL_OK;
}

int ocp_layout_n_vars(const OcpLayout *L) { return L->nx + L->N * L->var_per + L->np + (L->free_tf ? 1 : 0); }

int ocp_layout_n_interval_rows(const OcpLayout *L) { return L->N * L->row_per; }

int ocp_layout_x(const OcpLayout *L, int k, int j) {
  if (j == 0) return k == 0 ? 0 : L->nx + (k - 1) * L->var_per + L->nu + L->d * L->nx;
  return L->nx + k * L->var_per + L->nu + (j - 1) * L->nx;
}

int ocp_layout_u(const OcpLayout *L, int k) { return L->nx + k * L->var_per; }

int ocp_layout_p(const OcpLayout *L) { return L->nx + L->N * L->var_per; }

int ocp_layout_tf(const OcpLayout *L) { return ocp_layout_p(L) + L->np; }

int ocp_layout_path_row(const OcpLayout *L, int k, int r) { return k * L->row_per + r; }

int ocp_layout_collocation_row(const OcpLayout *L, int k, int j) {
  return k * L->row_per + L->m_path + (j - 1) * L->nx;
}

int ocp_layout_continuity_row(const OcpLayout *L, int k) {
  return k * L->row_per + L->m_path + L->d * L->nx;
}

int ocp_layout_boundary_row(const OcpLayout *L, int i) { return L->N * L->row_per + i; }

int ocp_layout_var(const OcpLayout *L, int z, OcpPlace *at) {
  if (z < 0 || z >= ocp_layout_n_vars(L)) return HL_ERR_INPUT;
  if (z < L->nx) { /* X_00 */
    *at = (OcpPlace){OCP_VAR_X, 0, 0, z};
    return HL_OK;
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
  return HL_OK;
}

int ocp_layout_row(const OcpLayout *L, int g, int m_boundary, OcpPlace *at) {
  int nr = ocp_layout_n_interval_rows(L);
  if (g < 0 || g >= nr + m_boundary) return HL_ERR_INPUT;
  if (g >= nr) {
    *at = (OcpPlace){OCP_ROW_BOUNDARY, 0, 0, g - nr};
    return HL_OK;
  }
  int k = g / L->row_per, r = g % L->row_per;
  if (r < L->m_path) {
    *at = (OcpPlace){OCP_ROW_PATH, k, 0, r};
  } else {
    int c = r - L->m_path, j = c / L->nx;
    *at = j < L->d ? (OcpPlace){OCP_ROW_COLLOCATION, k, j + 1, c % L->nx} : (OcpPlace){OCP_ROW_CONTINUITY, k, 0, c % L->nx};
  }
  return HL_OK;
}
