/* Grids of parallel rows over a box, shared by the overlap and distance checks
 * (assembly.c, validate.c). Private to src/analysis. */
#ifndef MG_AN_ROWS_H
#define MG_AN_ROWS_H

#include "an_internal.h"

/* Rows along axis ax over the box [lo, hi]: nu x nv rows of length len, spacing hu x hv
 * (about cell, at least one row per side) across the other two axes u and v. */
typedef struct an_rows {
    int ax, u, v;
    long nu, nv;
    double hu, hv, len;
    mg_vec3 lo, d;
} an_rows;

void an_rows_init(an_rows *r, mg_vec3 lo, mg_vec3 hi, int ax, double cell);
/* start of the row at cell offsets fu, fv (row index plus its phase inside the cell) */
mg_vec3 an_rows_start(const an_rows *r, double fu, double fv);

/* total length shared by two sorted interval lists */
double an_ivals_overlap(const mg_ivals *a, const mg_ivals *b);

#endif
