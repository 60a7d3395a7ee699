/* Internal helpers of the analysis module (src/analysis/). Not public API. */
#ifndef MG_AN_INTERNAL_H
#define MG_AN_INTERNAL_H

#include "migumi/analysis.h"

#include <math.h>

static inline double an_dot3(mg_vec3 a, mg_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline mg_vec3 an_sub3(mg_vec3 a, mg_vec3 b) { return (mg_vec3){a.x - b.x, a.y - b.y, a.z - b.z}; }
static inline mg_vec3 an_add3(mg_vec3 a, mg_vec3 b) { return (mg_vec3){a.x + b.x, a.y + b.y, a.z + b.z}; }
static inline mg_vec3 an_scale3(mg_vec3 a, double s) { return (mg_vec3){a.x * s, a.y * s, a.z * s}; }
static inline double an_get3(mg_vec3 a, int k) { return k == 0 ? a.x : (k == 1 ? a.y : a.z); }
static inline void an_set3(mg_vec3 *a, int k, double v)
{
    if (k == 0)
        a->x = v;
    else if (k == 1)
        a->y = v;
    else
        a->z = v;
}
static inline mg_vec3 an_cross3(mg_vec3 a, mg_vec3 b)
{
    return (mg_vec3){a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

/* rotation part only */
mg_vec3 an_rot(const mg_xform *x, mg_vec3 p);
mg_xform an_xform_inverse(const mg_xform *x);
/* A frame carried by a rigid placement (origin moved, axes rotated). */
mg_frame an_frame_xform(const mg_xform *x, const mg_frame *f);
/* qsort comparator of doubles, ascending. */
int an_cmp_double(const void *a, const void *b);

/* number of cell centres lo + (k + 0.5) h, 0 <= k < n, inside the set */
long iv_count_centres(const mg_ivals *s, double lo, double h, long n);

/* prism line intervals in the part frame */
mg_status an_prism_line(const mg_prism *pr, mg_vec3 p, mg_vec3 d, mg_ivals *out, mg_ivals *tmp,
                        mg_error *err);
/* intervals inside the part for a line in the part's assembled frame */
mg_status an_part_line_local(const mg_an_part *p, mg_vec3 q, mg_vec3 d, double tmin, double tmax,
                             mg_ivals *out, mg_ivals *w1, mg_ivals *w2, mg_ivals *w3,
                             mg_error *err);
bool an_part_contains_local(const mg_an_part *p, mg_vec3 q);
bool an_prism_contains(const mg_prism *pr, mg_vec3 q);

/* shapes */
mg_status an_rect_shape(double x0, double y0, double x1, double y1, mg_shape *out, mg_error *err);
mg_status an_polygon_shape(const mg_vec2 *pts, size_t n, mg_shape *out, mg_error *err);
/* an affine map p -> A p + t of every loop; arcs kept when A is a similarity, flattened
 * to chord error tol otherwise; orientation fixed when det A < 0 */
mg_status an_shape_affine(const mg_shape *s, const double A[2][2], mg_vec2 t, double tol,
                          mg_shape *out, mg_error *err);
/* convert the loops of a shape into a CSG tree (loop leaves, holes subtracted) */
mg_csg *an_shape_to_csg(const mg_shape *s);
/* boolean helpers that tolerate empty operands */
mg_status an_bool(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *out, mg_error *err);
/* in-place: *acc = *acc op b */
mg_status an_bool_acc(mg_shape *acc, const mg_shape *b, mg_boolop op, mg_error *err);

/* millability helpers (millable.c) */
mg_status an_cover_cuts(const mg_an_part *p, size_t ci, double ztop, mg_shape *out, mg_error *err);
/* The extent of the part's stock box along f's normal (f's z). */
void an_stock_extent(const mg_an_part *p, const mg_frame *f, double *ztop, double *zbot);
mg_status an_stock_projection(const mg_an_part *p, const mg_frame *f, mg_shape *out, double *ztop,
                              double *zbot, mg_error *err);

/* Gauss-Legendre nodes/weights on [-1, 1], n in 1..8 */
void an_gauss(int n, double *x, double *w);

#endif
