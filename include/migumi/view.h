/* migumi view — a self-contained interactive viewer of a joint: one HTML file (WebGL2,
 * no network access, every mesh embedded) with a method switch, overlap / gap regions,
 * the assembly path, an exploded view, a section plane with the bit's mill paths and a
 * metrics panel. See docs/viewer.md.
 *
 * The page's HTML, JavaScript and CSS live in web/ and are compiled into the library;
 * the writer adds one JSON data block (numbers, base64 of quantised arrays).
 *
 * What is exact and what is drawn:
 *  - parts are meshes of the evaluated parts (src/solid) at the method's cuts as written;
 *  - overlap and gap regions are stacks of slabs along one axis, each slab the exact 2D
 *    region (overlap: covered by two parts of the method; gap: in the design union but
 *    in no part of the method) of the section at the slab's centre, extruded over the
 *    slab; slab boundaries lie on every stock face and cut floor along that axis, so a
 *    joint whose cuts all face that axis is drawn exactly (up to arc flattening);
 *  - sections are exact sections at a fixed set of positions per axis;
 *  - metrics come from mg_evaluate_model and mg_millability (analysis.h).
 * The output bytes depend only on the inputs (no time stamps). */
#ifndef MIGUMI_VIEW_H
#define MIGUMI_VIEW_H

#include "migumi/common.h"
#include "migumi/mxg.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One method shown in the page: a joint model whose cuts are milled as written (a
 * baseline, an optimised joint), or the design itself (model NULL: the design joint at
 * r = 0). */
typedef struct mg_view_method {
    const char *name;        /* label in the page ("design", "mo", ...) */
    const mg_joint *model;   /* NULL: the design */
} mg_view_method;

typedef struct mg_view_opts {
    double radius;     /* bit radius in mm (NAN: the design's tool radius) */
    double key;        /* assembly state shown first (0 = assembled) */
    int resolution;    /* mesh cells along each part's longest side; 0 = 64 */
    int slabs;         /* overlap / gap slabs across the joint (at least); 0 = 40 */
    int sections;      /* section positions per axis; 0 = 24 */
    double flatten;    /* mm, chord error of arcs drawn as polylines; 0 = 0.05 */
    const char *title; /* page title; NULL: the joint's name or "joint" */
} mg_view_opts;
mg_view_opts mg_view_opts_default(void);

/* The model of a method by name: "design" (a copy of j), "mo", "odf", "dogbone", "tbone"
 * (mg_baseline) or "optimised" / "optimized" (mg_joint_optimize with the flip method) at
 * radius r (NAN: the joint's tool radius). Fails with MG_ERR_INPUT on another name. */
mg_status mg_view_method_model(const mg_joint *j, const char *name, double r, mg_joint **out,
                               mg_error *err);

/* The page for `design` and the methods (at most MG_VIEW_MAX_METHODS, at least one). */
#define MG_VIEW_MAX_METHODS 16
mg_status mg_view_html(const mg_joint *design, const mg_view_method *methods, size_t nmethods,
                       const mg_view_opts *o, mg_buf *out, mg_error *err);
/* The same, written atomically to `path`. */
mg_status mg_view_save(const mg_joint *design, const mg_view_method *methods, size_t nmethods,
                       const mg_view_opts *o, const char *path, mg_error *err);

/* The page's sources as compiled in (web/viewer.html, viewer.js, viewer.css). */
const char *mg_view_asset(const char *name);

#ifdef __cplusplus
}
#endif
#endif
