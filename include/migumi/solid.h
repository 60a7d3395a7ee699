/* migumi solid — parts of a joint in 3D at a bit radius, and their meshes.
 *
 * A part is its stock minus the union of its cuts; each cut removes the semi-infinite
 * prism { (x, y, z) in the cut frame : (x, y) in open(profile, r), z >= -depth }.
 * With r = 0 this is the design (MXG_0); with r > 0 the naively milled part (MXG_r).
 * The 2D shapes are evaluated once (mg_csg_eval, then mg_shape_open) when the solid is
 * built; point membership is then exact and the distance function is the max/min
 * combination of exact 2D signed distances (a lower bound of the true distance, exact
 * in sign), good for ray marching and meshing.
 *
 * Meshing (see docs/solid.md) is a feature-preserving surface extraction on a regular
 * grid: vertices on grid edges at the exact surface crossing, one vertex per surface
 * patch of a cell at the solution of a mass-point regularised QEF built from exact
 * normals, fan triangulation of each patch and edge flips across sharp features. The
 * output is always a closed, consistently oriented 2-manifold.
 *
 * A solid refers to (does not copy) the joint it was built from: keep the joint alive. */
#ifndef MIGUMI_SOLID_H
#define MIGUMI_SOLID_H

#include "migumi/common.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

struct mg_seg_cache; /* private: the shape's segments with their arc geometry */

typedef struct mg_solid_cut {
    const mg_cut *src;
    mg_frame frame;
    double depth;
    double radius;      /* effective bit radius used for this cut */
    mg_shape shape;     /* the removed profile: open(eval(profile), radius) */
    mg_bbox2 bbox;      /* of shape (empty: minx > maxx) */
    struct mg_seg_cache *segs; /* for fast exact distance queries */
} mg_solid_cut;

typedef struct mg_solid_part {
    const mg_part *src;
    size_t index;        /* in joint->parts */
    mg_xform place;      /* world = place(assembled) */
    mg_xform inv;        /* assembled = inv(world) */
    mg_solid_cut *cuts;
    size_t ncuts;
    mg_shape stock_shape; /* MG_STOCK_EXTRUDE: the evaluated profile */
    struct mg_seg_cache *stock_segs;
    mg_vec3 lo, hi;       /* stock bounding box, assembled frame */
} mg_solid_part;

typedef struct mg_solid {
    const mg_joint *joint;
    double radius;       /* radius in force (NAN given: the joint's tool radius) */
    bool design;         /* every cut at r = 0, overrides ignored */
    double key;          /* assembly state in force */
    mg_solid_part *parts;
    size_t nparts;
} mg_solid;

enum {
    MG_SOLID_DESIGN = 1u  /* ignore every radius: the r = 0 design, profiles not opened */
};

/* Build the solid of every part at bit radius `radius` (NAN = the joint's tool radius;
 * per-cut overrides apply unless MG_SOLID_DESIGN) in assembly state `key` (0 = assembled). */
mg_status mg_solid_build(const mg_joint *j, double radius, double key, unsigned flags,
                         mg_solid **out, mg_error *err);
void mg_solid_free(mg_solid *s);
/* Move every part to assembly state `key`. */
void mg_solid_set_state(mg_solid *s, double key);
/* Place one part explicitly (world = x(assembled)). */
void mg_solid_part_set_xform(mg_solid_part *p, const mg_xform *x);
mg_xform mg_xform_inverse(const mg_xform *x);

/* Signed distance bound in the part's assembled frame (negative inside); grad (optional)
 * receives the unit outward normal of the active surface term. */
double mg_solid_part_sdf_local(const mg_solid_part *p, mg_vec3 q, mg_vec3 *grad);
/* Same at a world point (placement applied). */
double mg_solid_part_sdf(const mg_solid_part *p, mg_vec3 w, mg_vec3 *grad);
/* Exact membership (the closed solid minus its boundary is "inside"; boundary points may
 * go either way). */
bool mg_solid_part_contains_local(const mg_solid_part *p, mg_vec3 q);
bool mg_solid_part_contains(const mg_solid_part *p, mg_vec3 w);
/* World bounding box (of the placed stock box). */
void mg_solid_part_bbox(const mg_solid_part *p, mg_vec3 *lo, mg_vec3 *hi);
/* Smallest arc radius on any cut or stock profile boundary (INFINITY when none). */
double mg_solid_part_min_arc_radius(const mg_solid_part *p);
/* Centre of the world bounding box. */
mg_vec3 mg_solid_part_center(const mg_solid_part *p);
/* Displacement used by exploded views: the last assembly state's translation of each
 * part (relative to assembled), or, with no states, offsets along the line between part
 * centres. out[i] for part i; `scale` multiplies the displacement. */
void mg_solid_explode_offsets(const mg_solid *s, double scale, mg_vec3 *out);

/* ---- meshes ---- */
typedef struct mg_mesh {
    double *v;    /* 3 * nv coordinates */
    size_t nv, capv;
    uint32_t *t;  /* 3 * nt vertex indices, counter-clockwise seen from outside */
    size_t nt, capt;
} mg_mesh;

typedef struct mg_mesh_opts {
    int resolution;    /* grid cells along the longest stock side; 0 = from tolerance */
    double tolerance;  /* mm, chord error target on curved walls; 0 = 0.01 */
    double cell;       /* mm, explicit cell size (overrides both when > 0) */
    int max_cells;     /* cap on cells along the longest side; 0 = 400 */
    bool keep_grid;    /* skip the geometry-preserving simplification (mg_mesh_simplify) */
} mg_mesh_opts;

/* Statistics of the last meshing (optional output). */
typedef struct mg_mesh_stats {
    double cell;         /* cell size used */
    size_t crossings;    /* edge crossing vertices */
    size_t patches;      /* cell patch vertices */
    size_t features;     /* of which on sharp features */
    size_t flips;        /* edge flips across features */
} mg_mesh_stats;

void mg_mesh_init(mg_mesh *m);
void mg_mesh_free(mg_mesh *m);
/* Mesh one part in world coordinates (its placement applied). */
mg_status mg_solid_part_mesh(const mg_solid_part *p, const mg_mesh_opts *o, mg_mesh *out,
                             mg_mesh_stats *stats, mg_error *err);

/* Collapse edges that do not change the surface (planar regions, straight feature
 * lines): the point set, closedness and orientation are preserved. */
mg_status mg_mesh_simplify(mg_mesh *m, mg_error *err);

/* Enclosed (signed) volume; > 0 for an outward oriented closed mesh. */
double mg_mesh_volume(const mg_mesh *m);
double mg_mesh_area(const mg_mesh *m);
typedef struct mg_mesh_check {
    size_t edges;            /* undirected edges */
    size_t boundary_edges;   /* used once */
    size_t nonmanifold_edges;/* used three times or more */
    size_t misoriented_edges;/* used twice in the same direction */
    size_t degenerate;       /* triangles of (near) zero area or repeated vertices */
    double volume;
    bool ok;                 /* closed, manifold, oriented, no degenerate, volume > 0 */
} mg_mesh_check;
void mg_mesh_validate(const mg_mesh *m, mg_mesh_check *out);

/* Writers (atomic). STL: binary, unit normals. OBJ: shared vertices. */
mg_status mg_mesh_write_stl(const mg_mesh *m, const char *name, const char *path, mg_error *err);
mg_status mg_mesh_write_obj(const mg_mesh *m, const char *name, const char *path, mg_error *err);
/* 3MF: all meshes in one package, unit="millimeter", one object and build item each. */
mg_status mg_mesh_write_3mf(const mg_mesh *const *meshes, const char *const *names, size_t n,
                            const char *path, mg_error *err);

/* Mesh every part of s and write them into `dir` (created if missing): format "stl" or
 * "obj" writes DIR/<part>.<ext> per part, "3mf" writes DIR/<stem>.3mf with all parts.
 * Part names are sanitised for file names. files[i] describes each written file. */
typedef struct mg_mesh_file {
    char *path;
    char *part;        /* NULL for a 3MF with every part */
    size_t triangles;
    double volume;     /* mm^3 */
    bool closed;       /* passed mg_mesh_validate */
    double seconds;    /* meshing time */
} mg_mesh_file;
mg_status mg_solid_write_meshes(const mg_solid *s, const mg_mesh_opts *o, const char *format,
                                const char *dir, const char *stem, mg_mesh_file **files,
                                size_t *nfiles, mg_error *err);
void mg_mesh_files_free(mg_mesh_file *f, size_t n);
/* Make a directory and its parents (like mkdir -p). */
mg_status mg_make_dirs(const char *dir, mg_error *err);

#ifdef __cplusplus
}
#endif
#endif
