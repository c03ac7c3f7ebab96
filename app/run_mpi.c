/* run_mpi.c: the MPI hooks of the runner. Compiled twice: into every binary without
 * HYPOLOAD_MPI (no backend: `--mpi` says to use hypoload-mpi), and by mk/run.mk with mpicc and
 * -DHYPOLOAD_MPI into the hypoload-mpi binary. */
#include <stddef.h>

#include "run.h"

#ifndef HYPOLOAD_MPI

const RunMpi *run_mpi_backend(void) { return NULL; }

#else
#include <mpi.h>

static int mpi_init(int *argc, char ***argv) { return MPI_Init(argc, argv) == MPI_SUCCESS ? 0 : -1; }
static int mpi_rank(void) { int r = 0; MPI_Comm_rank(MPI_COMM_WORLD, &r); return r; }
static int mpi_size(void) { int n = 1; MPI_Comm_size(MPI_COMM_WORLD, &n); return n; }
static void mpi_barrier(void) { MPI_Barrier(MPI_COMM_WORLD); }
static int mpi_max_int(int v) {
  int out = v;
  MPI_Allreduce(&v, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return out;
}
static void mpi_finalize(void) { MPI_Finalize(); }
static void mpi_abort_all(int code) { MPI_Abort(MPI_COMM_WORLD, code); }

const RunMpi *run_mpi_backend(void) {
  static const RunMpi b = {mpi_init, mpi_rank, mpi_size, mpi_barrier, mpi_max_int, mpi_finalize,
                           mpi_abort_all};
  return &b;
}
#endif
