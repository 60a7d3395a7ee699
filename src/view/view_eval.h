/* Private to src/view: what the viewer asks of the evaluated joint (parts as written at
 * a bit radius), in one place so that the page code does not depend on how parts are
 * evaluated. */
#ifndef MG_VIEW_EVAL_H
#define MG_VIEW_EVAL_H

#include "view_data.h"

#include "migumi/analysis.h"
#include "migumi/view.h"

typedef struct vw_joint vw_joint;

/* A joint's parts placed assembled: every cut milled as written (millability tested at
 * `radius`), or the design (r = 0, every radius ignored). */
mg_status vw_joint_build(const mg_joint *j, double radius, bool design, vw_joint **out, mg_error *err);
void vw_joint_free(vw_joint *v);
mg_status vw_check_radius(double r, mg_error *err);

void vw_explode_offsets(const vw_joint *v, mg_vec3 *out);
mg_status vw_evaluate(const mg_joint *model, const vw_joint *design, double r, const mg_coupling_opts *co,
                      mg_model_eval *out, mg_error *err);
mg_status vw_millability(const vw_joint *v, double r, mg_mill_report *out, mg_error *err);
/* The bit centre's path of a cut (boundary of erode(removed region, r)) at its floor,
 * assembled coordinates; nothing when r is 0. */
mg_status vw_mill_path(const vw_joint *v, size_t part, size_t cut, double r, double tol, vw_poly *out,
                       mg_error *err);
/* The mesh of a part (assembled), `res` cells along its longest side; arrays malloc'd. */
mg_status vw_part_mesh(const vw_joint *v, size_t part, int res, double **verts, size_t *nv, uint32_t **tris,
                       size_t *nt, mg_error *err);
/* The exact section of a part in the plane z = 0 of f. */
mg_status vw_section(const vw_joint *v, size_t part, const mg_frame *f, mg_shape *out, mg_error *err);
/* A boolean that shortcuts empty operands. */
mg_status vw_bool(const mg_shape *a, const mg_shape *b, mg_boolop op, mg_shape *out, mg_error *err);

/* The plane normal to axis (0, 1, 2) at coordinate c: (u, v, n) = (y, z, x), (z, x, y),
 * (x, y, z). */
mg_frame vw_axis_frame(int axis, double c);

/* Slabs along one axis for the overlap / gap regions: z[0] < ... < z[n]. */
typedef struct vw_slabs {
    int axis;
    double *z;
    size_t n;
} vw_slabs;
void vw_slabs_free(vw_slabs *s);
/* The axis most cuts face; boundaries on every stock face and on the plane and floor of
 * every cut facing it; intervals subdivided to about `min_slabs` across the joint unless
 * every cut and stock is constant along the axis (then the slabs are exact). */
mg_status vw_slabs_plan(const mg_joint *design, const mg_view_method *m, size_t nm, int min_slabs,
                        vw_slabs *out, mg_error *err);
/* Per slab: the union of the design parts' sections at its centre (array of s->n). */
mg_status vw_design_unions(const vw_joint *design, const vw_slabs *s, mg_shape **out, mg_error *err);
/* Overlap (covered by two parts) and gap (in the design union, in no part) at slab k's
 * centre. */
mg_status vw_slab_regions(const vw_joint *v, const vw_slabs *s, size_t k, const mg_shape *design_union,
                          mg_shape *overlap, mg_shape *gap, mg_error *err);

#endif
