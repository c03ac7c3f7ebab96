# Makefile: builds hypoload, its tests and its benchmarks.
#
#   make deps    install the Debian packages listed in deps.txt (nothing if present)
#   make         build build/rel/hypoload (B=DIR puts every output under DIR instead)
#   make run     set up and run the main job on the bundled default study
#   make test    set up, build with ASan+UBSan and run every test (tests/run.sh; docs/TESTING.md)
#   make install put the binary, stdlib, editor files and man page under PREFIX (mk/install.mk)
#   make bench-* benchmarks (see docs/PERFORMANCE.md)
#
# Every lang/*.c, src/*.c and app/*.c is part of the program; app/main.c holds main().
# Libraries live in lang/ and src/; app/ is the application layer (commands, runner, executors).
# A unit test is tests/unit/test_<name>.c (cmocka); it links every object but main.o.
# A test suite is an executable tests/suites/<name>.sh run by tests/run.sh.

CC      ?= cc
B       ?= build
CSTD    := -std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE
WARN    := -Wall -Wextra -Werror -Wno-unused-parameter
CPPFLAGS += -Iinclude -Ilang -Isrc -Iapp -I/usr/include/coin -I/usr/include/suitesparse \
            $(shell pkg-config --cflags libxml-2.0 2>/dev/null)
# ---- libraries: the one list, each with the modules that need it (packages: deps.txt) ----------
# nlp_ipopt.c: IPOPT (MUMPS inside); nlp_nlopt.c, adapt_calib.c: NLopt
LDLIBS  := -lipopt -lnlopt
# ode.c, adapt_cvodes.c: CVODES with its dense linear solver
LDLIBS  += -lsundials_cvodes -lsundials_nvecserial -lsundials_sunlinsoldense -lsundials_sunmatrixdense
# osim*.c: libxml2; sx_codegen.c: dlopen of generated code; sx_func.c: threads; libm
LDLIBS  += -lxml2 -ldl -lpthread -lm
# BLAS: MUMPS (inside IPOPT) does its dense kernels with whatever libblas.so.3 the loader finds.
# The program names Debian's serial OpenBLAS (deps.txt) as a direct dependency found through
# its RUNPATH, so MUMPS uses it whatever the system's libblas.so.3 alternative points to, and
# one thread per solve. `ldd build/rel/hypoload | grep blas` shows which one a binary loads;
# BLAS=reference builds without it (docs/PERFORMANCE.md "Tracking at 3-D scale").
BLAS     ?= openblas
BLAS_DIR := /usr/lib/$(shell $(CC) -print-multiarch 2>/dev/null)/openblas-serial
ifeq ($(BLAS)$(wildcard $(BLAS_DIR)/libblas.so.3),openblas$(BLAS_DIR)/libblas.so.3)
LDLIBS  += -L$(BLAS_DIR) -Wl,-rpath,$(BLAS_DIR) -Wl,--push-state,--no-as-needed -l:libblas.so.3 -Wl,--pop-state
endif
# path_poly.c: LAPACK's dgels (the polynomial-surrogate least squares)
LDLIBS  += -llapack -lblas
# ode.c: CVODES' sparse direct solver KLU (ODE_KLU, from SuiteSparse)
LDLIBS  += -lsundials_sunlinsolklu -lsundials_sunmatrixsparse -lklu
# report_plot.c: cairo draws the report's figures
LDLIBS  += -lcairo

# V=1 shows the full compiler command lines.
V ?= 0
ifeq ($(V),0)
Q = @
say = printf '  %-6s %s\n' $(1) $(2);
endif

REL_CFLAGS  := $(CSTD) $(WARN) -O2 -g
ASAN_CFLAGS := $(CSTD) $(WARN) -O1 -g -fno-omit-frame-pointer \
               -fsanitize=address,undefined -fno-sanitize-recover=undefined

SRCS      := $(sort $(wildcard lang/*.c src/*.c app/*.c))
LIB_SRCS  := $(filter-out app/main.c,$(SRCS))
TEST_SRCS := $(sort $(wildcard tests/unit/test_*.c))
HEADERS   := $(wildcard include/hypoload/*.h lang/*.h src/*.h app/*.h)

REL_OBJS  := $(LIB_SRCS:%.c=$(B)/rel/%.o)
ASAN_OBJS := $(LIB_SRCS:%.c=$(B)/asan/%.o)
TESTS     := $(TEST_SRCS:tests/unit/%.c=$(B)/asan/tests/%)

.PHONY: all deps run test test-only check-deps bench clean
all: $(B)/rel/hypoload

# ---- dependencies (package list: deps.txt) --------------------------------------------------
PACKAGES := $(shell sed -e 's/\#.*//' deps.txt)
deps:
	@missing=""; for p in $(PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  SUDO=""; [ "$$(id -u)" = 0 ] || SUDO=sudo; \
	  $$SUDO apt-get update -q && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -q $$missing; \
	fi

# ---- program --------------------------------------------------------------------------------
# Each object depends on the headers it includes (the compiler writes them to a .d file beside
# it), so a header edit rebuilds only what includes it.
DEPFLAGS = -MMD -MP

$(B)/rel/%.o: %.c
	@mkdir -p $(dir $@)
	$(Q)$(call say,CC,$<)$(CC) $(REL_CFLAGS) $(DEPFLAGS) $(CPPFLAGS) -c $< -o $@

$(B)/asan/%.o: %.c
	@mkdir -p $(dir $@)
	$(Q)$(call say,CC-SAN,$<)$(CC) $(ASAN_CFLAGS) $(DEPFLAGS) $(CPPFLAGS) -c $< -o $@

-include $(wildcard $(B)/rel/*/*.d $(B)/asan/*/*.d $(B)/asan/tests/*.d)

$(B)/rel/hypoload: $(B)/rel/app/main.o $(REL_OBJS)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $^ -o $@ $(LDLIBS)

$(B)/asan/hypoload: $(B)/asan/app/main.o $(ASAN_OBJS)
	$(Q)$(call say,LD,$@)$(CC) $(ASAN_CFLAGS) $^ -o $@ $(LDLIBS)

$(B)/asan/tests/%: tests/unit/%.c $(ASAN_OBJS)
	@mkdir -p $(dir $@)
	$(Q)$(call say,LD,$@)$(CC) $(ASAN_CFLAGS) $(DEPFLAGS) -MF $@.d -MT $@ $(CPPFLAGS) $< $(ASAN_OBJS) -o $@ -lcmocka $(LDLIBS)

# deps first, then the build in a second make: under -j the compilers must not start before the
# packages they need are installed.
run: deps
	@$(MAKE) --no-print-directory $(B)/rel/hypoload
	@$(MAKE) --no-print-directory run-default

test: deps
	@$(MAKE) --no-print-directory test-only

test-only: $(B)/asan/hypoload $(TESTS)
	@HYPOLOAD=$(B)/asan/hypoload TEST_LOGS=$(B)/test-logs sh tests/run.sh $(TESTS)

# Benchmark and fuzzing targets live in their own fragments, one per module.
-include $(sort $(wildcard mk/*.mk))

clean:
	rm -rf build
