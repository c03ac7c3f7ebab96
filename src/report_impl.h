/* report_impl.h: helpers shared by the report module's files. */
#ifndef HYPOLOAD_REPORT_IMPL_H
#define HYPOLOAD_REPORT_IMPL_H

#include "hypoload/error.h"
#include "hypoload/report.h"

/* "0.17 g" for a condition with a gravity level, else its name. */
void report_condition_label(const ResultsCondition *c, char *buf, size_t n);
/* Writes "path: what: strerror" into err. */
int report_fail(HlError *err, int status, const char *path, const char *what);
/* HTML-escaped text. */
void report_html_text(FILE *f, const char *s);

#endif
