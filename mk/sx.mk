# mk/sx.mk: benchmarks of the numeric core (docs/PERFORMANCE.md, "Numeric core").
#   make bench-sx              the chain benchmark line of ../shared/bench/CHAIN.md, VM throughput,
#                              memory and construction scaling
#   make bench-sx-callgrind    instruction counts of the same run under callgrind (noise-free ratios)
.PHONY: bench-sx bench-sx-callgrind

$(B)/rel/bench_sx: tests/bench/bench_sx.c $(REL_OBJS) $(HEADERS) tests/unit/test_sx_chain.h tests/unit/test_sx_random.h
	@mkdir -p $(dir $@)
	$(Q)$(call say,LD,$@)$(CC) $(REL_CFLAGS) $(CPPFLAGS) -Itests/unit $< $(REL_OBJS) -o $@ $(LDLIBS)

bench-sx: $(B)/rel/bench_sx
	$(B)/rel/bench_sx $(B)/sx-cache

# Instructions per call (callgrind counts are independent of the machine's load); the cache of
# generated code from bench-sx is reused, so run bench-sx first to avoid compiling under valgrind.
bench-sx-callgrind: $(B)/rel/bench_sx
	@for n in 10 37; do \
	  valgrind --tool=callgrind --callgrind-out-file=$(B)/sx-callgrind-$$n.out \
	    $(B)/rel/bench_sx $(B)/sx-cache --callgrind $$n >/dev/null 2>&1 || exit 1; \
	  callgrind_annotate --inclusive=yes --threshold=100 --auto=no $(B)/sx-callgrind-$$n.out | \
	    awk -v n=$$n '$$0 !~ /=>/ && match($$0, /:cg_[a-z_]+/) { k = substr($$0, RSTART + 4, RLENGTH - 4); \
	      gsub(",", "", $$1); v[k] = $$1 / 100 } END { printf "chain n=%d instructions per call:", n; \
	      split("hand f_vm f_gen jac_vm jac_gen hess_vm hess_gen", o, " "); \
	      for (i = 1; i <= 7; i++) printf " %s=%.0f", o[i], v[o[i]]; \
	      printf "\n#   ratios: f_vm/hand=%.2f f_gen/hand=%.2f jac_vm/f_vm=%.2f hess_vm/f_vm=%.2f jac_gen/f_gen=%.2f hess_gen/f_gen=%.2f\n", \
	        v["f_vm"]/v["hand"], v["f_gen"]/v["hand"], v["jac_vm"]/v["f_vm"], v["hess_vm"]/v["f_vm"], \
	        v["jac_gen"]/v["f_gen"], v["hess_gen"]/v["f_gen"] }'; \
	done
