# mk/fuzzio.mk: libFuzzer harnesses for the files a user supplies other than study files
# (docs/TESTING.md, "Model and data inputs").
#
#   make fuzz-io                  build the six harnesses and run each for FUZZ_IO_SECONDS
#                                 (default 60) on one core
#   make fuzz-io-build            only build them: $(B)/fuzz-io/fuzz_{osim,table,loads,pathcache,pipeline,c3d}
#   make fuzz-io FUZZ_IO_ONLY=osim FUZZ_IO_SECONDS=600   one harness, longer
#
# Every library object is rebuilt with clang -fsanitize=fuzzer-no-link,address,undefined under
# $(B)/fuzz-io/. Seed corpora: fuzz/io/seeds/<harness>/ (small hand-written files) plus seeds
# generated here from ../shared/oracle into $(B)/fuzz-io/seeds/ (never committed). New inputs
# found go to $(B)/fuzz-io/corpus/<harness>/, crashes to $(B)/fuzz-io/artifacts/.

FUZZ_IO_CC      ?= clang
FUZZ_IO_SECONDS ?= 60
FUZZ_IO_ONLY    ?= osim table loads pathcache pipeline c3d
FUZZ_IO_NAMES   := osim table loads pathcache pipeline c3d
FUZZ_IO_DIR     := $(B)/fuzz-io
FUZZ_IO_CFLAGS  := $(CSTD) -Wall -Wextra -Wno-unused-parameter -O1 -g -fno-omit-frame-pointer \
                   -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
FUZZ_IO_OBJS    := $(LIB_SRCS:%.c=$(FUZZ_IO_DIR)/obj/%.o)
FUZZ_IO_BINS    := $(FUZZ_IO_NAMES:%=$(FUZZ_IO_DIR)/fuzz_%)
FUZZ_IO_ORACLE  := ../shared/oracle
# -max_len per harness: models and loads files are larger than tables worth filtering.
FUZZ_IO_LEN_osim      := 100000
FUZZ_IO_LEN_table     := 16384
FUZZ_IO_LEN_loads     := 16384
FUZZ_IO_LEN_pathcache := 8192
FUZZ_IO_LEN_pipeline  := 8192
# c3d: the seeds (fuzz/io/seeds/c3d/, written by test_c3d with HYPOLOAD_C3D_SEEDS) are 1.5-3 kB
FUZZ_IO_LEN_c3d       := 16384

.PHONY: fuzz-io fuzz-io-build fuzz-io-seeds
.SECONDARY: $(FUZZ_IO_OBJS)
fuzz-io-build: $(FUZZ_IO_BINS)

$(FUZZ_IO_DIR)/obj/%.o: %.c $(HEADERS)
	@mkdir -p $(dir $@)
	$(Q)$(call say,CC-FUZ,$<)$(FUZZ_IO_CC) $(FUZZ_IO_CFLAGS) $(CPPFLAGS) -c $< -o $@

$(FUZZ_IO_DIR)/fuzz_%: fuzz/io/fuzz_%.c $(FUZZ_IO_OBJS) $(HEADERS)
	@mkdir -p $(dir $@)
	$(Q)$(call say,LD,$@)$(FUZZ_IO_CC) $(FUZZ_IO_CFLAGS) -Werror -fsanitize=fuzzer $(CPPFLAGS) \
	  $< $(FUZZ_IO_OBJS) -o $@ $(LDLIBS)

# Seeds from the oracle, made at fuzz time: whole small models and loads files, the first
# lines of tables (prefixed by the harness's parameter bytes).
fuzz-io-seeds:
	@d=$(FUZZ_IO_DIR)/seeds; rm -rf $$d; mkdir -p $$d/osim $$d/table $$d/loads $$d/pathcache $$d/pipeline $$d/c3d; \
	for f in $$(find -L $(FUZZ_IO_ORACLE)/ -name '*.osim' -size -100k 2>/dev/null); do \
	  cp $$f $$d/osim/$$(basename $$f); done; \
	for f in $$(find -L $(FUZZ_IO_ORACLE)/ -name '*.xml' 2>/dev/null | xargs grep -l ExternalLoads 2>/dev/null); do \
	  cp $$f $$d/loads/$$(basename $$f); done; \
	i=0; for f in $$(find -L $(FUZZ_IO_ORACLE)/ \( -name '*.mot' -o -name '*.sto' -o -name '*.trc' \) 2>/dev/null); do \
	  i=$$((i+1)); \
	  { printf '\000'; head -n 30 $$f; } > $$d/table/oracle_$$i; \
	  { printf '\000\100\002\040\012\010\010\040\040\000\000\200'; head -n 150 $$f; } > $$d/pipeline/oracle_$$i; \
	done; \
	echo "fuzz-io seeds: $$(ls $$d/osim | wc -l) models, $$(ls $$d/loads | wc -l) loads, $$i tables"

fuzz-io: fuzz-io-build fuzz-io-seeds
	@mkdir -p $(FUZZ_IO_DIR)/artifacts
	@for h in $(FUZZ_IO_ONLY); do \
	  mkdir -p $(FUZZ_IO_DIR)/corpus/$$h; \
	  case $$h in osim) len=$(FUZZ_IO_LEN_osim);; table) len=$(FUZZ_IO_LEN_table);; \
	    loads) len=$(FUZZ_IO_LEN_loads);; pathcache) len=$(FUZZ_IO_LEN_pathcache);; \
    c3d) len=$(FUZZ_IO_LEN_c3d);; \
	    *) len=$(FUZZ_IO_LEN_pipeline);; esac; \
	  echo "fuzz-io: $$h for $(FUZZ_IO_SECONDS) s"; \
	  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
	  $(FUZZ_IO_DIR)/fuzz_$$h -max_total_time=$(FUZZ_IO_SECONDS) -timeout=10 -rss_limit_mb=2048 \
	    -max_len=$$len -print_final_stats=1 -artifact_prefix=$(FUZZ_IO_DIR)/artifacts/$$h- \
	    $(FUZZ_IO_DIR)/corpus/$$h fuzz/io/seeds/$$h $(FUZZ_IO_DIR)/seeds/$$h \
	    2>&1 | tee $(FUZZ_IO_DIR)/$$h.log | grep -E '^(#[0-9]+ +DONE|==|SUMMARY|stat::|Done)' ; \
	  if grep -qE 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error|Test unit written' $(FUZZ_IO_DIR)/$$h.log; then \
	    echo "fuzz-io: $$h FAILED, see $(FUZZ_IO_DIR)/$$h.log"; exit 1; fi; \
	done
