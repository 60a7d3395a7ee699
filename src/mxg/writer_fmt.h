/* Private helpers shared by the .mxg writer and the MiGumi JSON exporter. */
#ifndef MG_MXG_WRITER_FMT_H
#define MG_MXG_WRITER_FMT_H

#include "migumi/common.h"

/* Shortest decimal text that reads back (strtod) to exactly v: "%.{1..17}g" with the
 * exponent written without '+' and leading zeros ("1e-5", "2.5e20"); -0 is written "0".
 * v must be finite. buf needs 32 bytes. */
void mx_fmt_double(char *buf, size_t cap, double v);

/* Append s as a double-quoted string with \" \\ \n \t \r escapes and \u00XX for the
 * other control characters; bytes >= 0x80 are copied as they are (UTF-8 kept). Both the
 * .mxg language and JSON read this form. */
void mx_buf_quoted(mg_buf *b, const char *s);

/* The .mxg text of one profile tree (what `profile` takes), numbers in round-trip form. */
#include "migumi/geom2.h"
mg_status mx_mxg_profile_text(const mg_csg *c, mg_buf *out, mg_error *err);

#endif
