/* Private to src/solid: the exact layered mesher (layers.c) used by mg_eval_part_mesh. */
#ifndef MIGUMI_SOLID_INTERNAL_H
#define MIGUMI_SOLID_INTERNAL_H

#include "migumi/solid.h"

/* Mesh under construction in a frame: point = x u + y v + h A (assembled frame). */
typedef struct lctx {
    const mg_eval_part *p;
    mg_vec3 A, u, v;
    double tol;
    mg_mesh *m;
    bool oom;
} lctx;
/* A 2D point of a polygon with its mesh vertex id (t: a parameter along an element). */
typedef struct tpt { double t; uint32_t vid; mg_vec2 p; } tpt;
/* A polygon loop; area signed (> 0: outer), parent = its outer loop (-1: none yet). */
typedef struct poly { tpt *a; size_t n, cap; double area; int parent; } poly;

/* Append a triangle (dropped when two ids are equal). */
void solid_add_tri(lctx *c, uint32_t a, uint32_t b, uint32_t d);
bool solid_cap_polys(lctx *c, poly *P, size_t n, bool flip);

/* The axis A (assembled frame) along which p is a stack of extrusions: every cut
 * parallel to A and the stock a prism along A (a box along any of its axes). */
bool solid_layers_axis(const mg_eval_part *p, mg_vec3 *axis);
/* Mesh a layered part exactly (assembled frame, arcs to chord error tol). *done is
 * false (and out may hold partial output) when p is not layered or a face could not be
 * triangulated: the caller falls back to the grid mesher. */
mg_status solid_layers_mesh(const mg_eval_part *p, double tol, mg_mesh *out, bool *done, mg_error *err);

/* Mesh a part exactly face by face (any cut directions; assembled frame, arcs to chord
 * error tol). *done is false when a face could not be triangulated. */
mg_status solid_faces_mesh(const mg_eval_part *p, double tol, mg_mesh *out, bool *done, mg_error *err);

#endif
