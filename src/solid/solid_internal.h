/* Private to src/solid: the exact layered mesher (layers.c) used by mg_eval_part_mesh. */
#ifndef MIGUMI_SOLID_INTERNAL_H
#define MIGUMI_SOLID_INTERNAL_H

#include "migumi/solid.h"

/* The axis A (assembled frame) along which p is a stack of extrusions: every cut
 * parallel to A and the stock a prism along A (a box along any of its axes). */
bool solid_layers_axis(const mg_eval_part *p, mg_vec3 *axis);
/* Mesh a layered part exactly (assembled frame, arcs to chord error tol). *done is
 * false (and out may hold partial output) when p is not layered or a face could not be
 * triangulated: the caller falls back to the grid mesher. */
mg_status solid_layers_mesh(const mg_eval_part *p, double tol, mg_mesh *out, bool *done, mg_error *err);

#endif
