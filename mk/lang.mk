# mk/lang.mk: fuzzing and benchmark targets of the study language (included by the Makefile).
#
#   make fuzz                 build the libFuzzer harness and fuzz for FUZZ_TIME seconds (60)
#   make fuzz FUZZ_TIME=1800  the long campaign recorded in docs/TESTING.md
#   make fuzz-build           only build $(B)/fuzz/fuzz_lang and its seed corpus
#   make fuzz-regress         run the harness once over tests/lang/fuzz_regressions/
#   make bench-lang           parse, evaluate and plan a generated 20,000-line study
#
# The harness (fuzz/fuzz_lang.c) links every library object built by clang with
# -fsanitize=fuzzer-no-link,address,undefined into $(B)/fuzz/. One core only (no -jobs/-workers).
# The seed corpus is assembled from fuzz/corpus/, stdlib/, studies/ and tests/lang/; the
# dictionary from the interpreter's keyword and unit tables (tools/editor_tables.c).

FUZZ_CC     ?= clang
FUZZ_TIME   ?= 60
# Warnings stay on but are not errors here: clang warns about things gcc (the project's
# compiler, -Werror in make test) does not, and a fuzz build must not fail on them.
FUZZ_CFLAGS := $(CSTD) $(filter-out -Werror,$(WARN)) -g -O1 -fno-omit-frame-pointer \
               -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
FUZZ_OBJS   := $(LIB_SRCS:%.c=$(B)/fuzz/%.o)
FUZZ_DIR    := $(B)/fuzz
# -fork=1: one worker process (one core) that is restarted after a crash, so a campaign goes on
# past the first finding and keeps every reproducer in $(FUZZ_DIR)/artifacts/.
FUZZ_ARGS   := -timeout=10 -rss_limit_mb=2048 -max_len=65536 -print_final_stats=1 \
               -fork=1 -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1 \
               -dict=$(FUZZ_DIR)/study.dict -artifact_prefix=$(FUZZ_DIR)/artifacts/

.PHONY: fuzz fuzz-build fuzz-regress bench-lang

$(FUZZ_DIR)/%.o: %.c $(HEADERS)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(CPPFLAGS) -c $< -o $@

$(FUZZ_DIR)/fuzz_lang: fuzz/fuzz_lang.c $(FUZZ_OBJS) $(HEADERS)
	@mkdir -p $(dir $@)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer $(CPPFLAGS) $< $(FUZZ_OBJS) -o $@ $(LDLIBS)

$(FUZZ_DIR)/study.dict: tools/fuzz_dict.sh tools/editor_tables.c lang/keywords.h lang/units_table.h lang/builtins_table.h
	@mkdir -p $(dir $@)
	sh tools/fuzz_dict.sh > $@

fuzz-build: $(FUZZ_DIR)/fuzz_lang $(FUZZ_DIR)/study.dict
	@rm -rf $(FUZZ_DIR)/seeds && mkdir -p $(FUZZ_DIR)/seeds $(FUZZ_DIR)/corpus $(FUZZ_DIR)/artifacts
	@for f in fuzz/corpus/* stdlib/*.study stdlib/*/*.study studies/*.study tests/lang/*/*.study \
	          tests/lang/fuzz_regressions/*; do \
	  [ -f "$$f" ] && cp "$$f" "$(FUZZ_DIR)/seeds/$$(echo "$$f" | tr / _)"; done; true
	@echo "seed corpus: $$(ls $(FUZZ_DIR)/seeds | wc -l) files in $(FUZZ_DIR)/seeds"

fuzz: fuzz-build
	$(FUZZ_DIR)/fuzz_lang $(FUZZ_ARGS) -max_total_time=$(FUZZ_TIME) $(FUZZ_DIR)/corpus $(FUZZ_DIR)/seeds

fuzz-regress: fuzz-build
	@if ls tests/lang/fuzz_regressions/* >/dev/null 2>&1; then \
	  $(FUZZ_DIR)/fuzz_lang -timeout=10 -rss_limit_mb=2048 tests/lang/fuzz_regressions/*; \
	else echo "no fuzz regressions"; fi

bench-lang: $(B)/rel/hypoload
	sh tools/bench_lang.sh $(B)/rel/hypoload $(B)/bench-lang
