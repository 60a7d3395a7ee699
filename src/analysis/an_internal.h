/* Internal helpers of the analysis module (src/analysis/). Not public API. */
#ifndef MG_AN_INTERNAL_H
#define MG_AN_INTERNAL_H

#include "migumi/analysis.h"

#include "migumi/vec.h"

#include <math.h>



/* boolean helpers that tolerate empty operands */
mg_status an_bool(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *out, mg_error *err);
/* in-place: *acc = *acc op b */
mg_status an_bool_acc(mg_shape *acc, const mg_shape *b, mg_boolop op, mg_error *err);

/* millability helpers (millable.c) */
mg_status an_cover_cuts(const mg_eval_part *p, size_t ci, double ztop, mg_shape *out, mg_error *err);

/* Gauss-Legendre nodes/weights on [-1, 1], n in 1..8 */
void an_gauss(int n, double *x, double *w);

#endif
