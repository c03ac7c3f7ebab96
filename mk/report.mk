# mk/report.mk: the report module draws its figures with cairo (libcairo2-dev, deps.txt).
LDLIBS += -lcairo
