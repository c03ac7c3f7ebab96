# mk/run.mk: hypoload-mpi, the same program with the runner's MPI backend (app/run_mpi.c
# compiled by mpicc with -DHYPOLOAD_MPI). Only this binary links libmpi.
#   make hypoload-mpi            build $(B)/rel/hypoload-mpi
#   (make test also builds $(B)/asan/hypoload-mpi for tests/suites/run_mpi.sh)
MPICC ?= mpicc

.PHONY: hypoload-mpi
hypoload-mpi: $(B)/rel/hypoload-mpi

$(B)/rel/mpi/run_mpi.o: app/run_mpi.c $(HEADERS)
	@mkdir -p $(dir $@)
	$(Q)$(call say,MPICC,$<)$(MPICC) $(REL_CFLAGS) $(CPPFLAGS) -DHYPOLOAD_MPI -c $< -o $@

$(B)/asan/mpi/run_mpi.o: app/run_mpi.c $(HEADERS)
	@mkdir -p $(dir $@)
	$(Q)$(call say,MPICC,$<)$(MPICC) $(ASAN_CFLAGS) $(CPPFLAGS) -DHYPOLOAD_MPI -c $< -o $@

$(B)/rel/hypoload-mpi: $(B)/rel/app/main.o $(filter-out $(B)/rel/app/run_mpi.o,$(REL_OBJS)) $(B)/rel/mpi/run_mpi.o
	$(Q)$(call say,LD,$@)$(MPICC) $(REL_CFLAGS) $^ -o $@ $(LDLIBS)

$(B)/asan/hypoload-mpi: $(B)/asan/app/main.o $(filter-out $(B)/asan/app/run_mpi.o,$(ASAN_OBJS)) $(B)/asan/mpi/run_mpi.o
	$(Q)$(call say,LD,$@)$(MPICC) $(ASAN_CFLAGS) $^ -o $@ $(LDLIBS)

test-only: $(B)/asan/hypoload-mpi
