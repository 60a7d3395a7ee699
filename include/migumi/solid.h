/* migumi solid — meshes of evaluated parts (include/migumi/eval.h), their checks and
 * the mesh writers (STL, OBJ, 3MF).
 *
 * Meshing (see docs/solid.md): parts that are stacks of extrusions along one axis (every
 * cut parallel to it) are meshed exactly from the evaluator's exact sections (planar
 * faces exact, arcs as chords within the tolerance); other parts exactly face by face
 * (prisms made polyhedra with chords within the tolerance, each face plane's one-sided
 * sections as exact 2D polygons). A fallback, and an option: a feature-preserving
 * surface extraction on a regular grid driven by the signed distance (vertices on grid
 * edges at the exact surface crossing, one vertex per surface patch of a cell at the
 * solution of a mass-point regularised QEF built from exact normals, fan triangulation of
 * each patch and edge flips across sharp features). The output is always a closed,
 * consistently oriented 2-manifold. */
#ifndef MIGUMI_SOLID_H
#define MIGUMI_SOLID_H

#include "migumi/common.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"
#include "migumi/eval.h"

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- meshes ---- */
typedef struct mg_mesh {
    double *v;    /* 3 * nv coordinates */
    size_t nv, capv;
    uint32_t *t;  /* 3 * nt vertex indices, counter-clockwise seen from outside */
    size_t nt, capt;
} mg_mesh;

/* Which mesher: AUTO takes the exact layered construction where the part allows it
 * (every cut parallel to one axis along which the stock is a prism), else the exact
 * face-by-face construction (cuts from any directions), and the grid mesher where
 * neither gives a valid mesh; LAYERS and FACES fail where that mesher does not apply. */
typedef enum mg_mesh_method { MG_MESH_AUTO = 0, MG_MESH_GRID, MG_MESH_LAYERS, MG_MESH_FACES } mg_mesh_method;
/* "auto", "grid", "layers", "faces". */
const char *mg_mesh_method_name(mg_mesh_method m);

typedef struct mg_mesh_opts {
    mg_mesh_method method;
    int resolution;    /* grid cells along the longest stock side; 0 = from tolerance */
    double tolerance;  /* mm, chord error target on curved walls; 0 = 0.01 */
    double cell;       /* mm, explicit cell size (overrides both when > 0) */
    int max_cells;     /* cap on cells along the longest side; 0 = 400 */
    bool keep_grid;    /* skip the geometry-preserving simplification (mg_mesh_simplify) */
} mg_mesh_opts;
/* Automatic mesher, tolerance 0.01 mm, at most 400 cells along the longest side. */
mg_mesh_opts mg_mesh_opts_default(void);

/* Statistics of the last meshing (optional output). */
typedef struct mg_mesh_stats {
    mg_mesh_method method; /* the mesher used (GRID or LAYERS) */
    double cell;         /* cell size used */
    size_t crossings;    /* edge crossing vertices */
    size_t patches;      /* cell patch vertices */
    size_t features;     /* of which on sharp features */
    size_t flips;        /* edge flips across features */
} mg_mesh_stats;

void mg_mesh_init(mg_mesh *m);
void mg_mesh_free(mg_mesh *m);
/* Mesh one part in world coordinates (its placement applied). */
mg_status mg_eval_part_mesh(const mg_eval_part *p, const mg_mesh_opts *o, mg_mesh *out,
                             mg_mesh_stats *stats, mg_error *err);

/* Collapse edges that do not change the surface (planar regions, straight feature
 * lines): the point set, closedness and orientation are preserved. */
mg_status mg_mesh_simplify(mg_mesh *m, mg_error *err);

/* Enclosed (signed) volume; > 0 for an outward oriented closed mesh. */
double mg_mesh_volume(const mg_mesh *m);
double mg_mesh_area(const mg_mesh *m);
/* Connected components: triangles sharing a vertex are one component. */
size_t mg_mesh_components(const mg_mesh *m);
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

/* Mesh every part of e and write them into `dir` (created if missing): format "stl" or
 * "obj" writes DIR/<part>.<ext> per part, "3mf" writes DIR/<stem>.3mf with all parts.
 * Part names are sanitised for file names. files[i] describes each written file. */
typedef struct mg_mesh_file {
    char *path;
    char *part;        /* NULL for a 3MF with every part */
    size_t triangles;
    double volume;     /* mm^3, of the mesh */
    double exact_volume; /* mm^3, of the model (mg_eval_part_volume) */
    bool closed;       /* passed mg_mesh_validate */
    double seconds;    /* meshing time */
} mg_mesh_file;
mg_status mg_mesh_write_parts(const mg_eval *e, const mg_mesh_opts *o, const char *format,
                                const char *dir, const char *stem, mg_mesh_file **files,
                                size_t *nfiles, mg_error *err);
void mg_mesh_files_free(mg_mesh_file *f, size_t n);
/* Make a directory and its parents (like mkdir -p). */
mg_status mg_make_dirs(const char *dir, mg_error *err);

#ifdef __cplusplus
}
#endif
#endif
