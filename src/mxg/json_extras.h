/* Private: the optional top-level "x-migumi" object that mg_json_export writes beside
 * "moduleList" so that what MiGumi's graph cannot express (joint metadata, tool radius,
 * cut names and per-cut radii, evaluated params) survives an export -> import round
 * trip. MiGumi itself ignores unknown top-level keys. See docs/json-interop.md. */
#ifndef MG_MXG_JSON_EXTRAS_H
#define MG_MXG_JSON_EXTRAS_H

#include "migumi/mxg.h"

#include <math.h>

#define MG_JX_KEY "x-migumi"            /* the object */
#define MG_JX_VERSION "version"         /* 1 */
#define MG_JX_UNIT "unit_mm"            /* mm per unit used by the export */
#define MG_JX_JOINT "joint"             /* {name, japanese, family, source, description} */
#define MG_JX_TOOL "tool_radius_mm"     /* number */
#define MG_JX_BITS "bits_mm"            /* [number]: every bit of the joint, tool radius first */
#define MG_JX_INCH "source_units_inch"  /* true when the model came from `units in` */
#define MG_JX_PARAMS "params"           /* [{name, value, overridden}] (informative) */
#define MG_JX_MORPH "morph"           /* {sketch node id: .mxg text of the profile with morphology} */
#define MG_JX_CUTS "cuts"               /* {cut LHF node id: {part, name, radius_mm?}} */
#define MG_JX_END_GRAIN "allow_end_grain" /* [part name]: the parts whose end grain the user
                                           * allows setups on (`allow end_grain`) */

/* The extent [*lo, *hi] of a stock along the unit direction n (exact for boxes and
 * cylinders; for extrusions the profile's bounding box is used). Decides which end of a
 * cut is open (import) and how far a cut must reach (export). Unbounded: -inf / inf. */
static inline void mg_jx_stock_extent(const mg_stock *s, mg_vec3 n, double *lo, double *hi)
{
    *lo = INFINITY;
    *hi = -INFINITY;
    if (s->kind == MG_STOCK_BOX) {
        for (int k = 0; k < 8; k++) {
            double d = ((k & 1) ? s->max.x : s->min.x) * n.x + ((k & 2) ? s->max.y : s->min.y) * n.y +
                       ((k & 4) ? s->max.z : s->min.z) * n.z;
            *lo = fmin(*lo, d);
            *hi = fmax(*hi, d);
        }
    } else if (s->kind == MG_STOCK_CYLINDER) {
        double an = s->axis.x * n.x + s->axis.y * n.y + s->axis.z * n.z;
        double e = s->radius * sqrt(fmax(0.0, 1.0 - an * an));
        double b = s->base.x * n.x + s->base.y * n.y + s->base.z * n.z, t = b + s->length * an;
        *lo = fmin(b, t) - e;
        *hi = fmax(b, t) + e;
    } else {
        mg_bbox2 bb = mg_csg_bbox(s->profile);
        if (!(bb.minx <= bb.maxx) || !isfinite(bb.minx) || !isfinite(bb.maxx) || !isfinite(bb.miny) ||
            !isfinite(bb.maxy)) {
            *lo = -INFINITY;
            *hi = INFINITY;
            return;
        }
        for (int k = 0; k < 8; k++) {
            mg_vec3 p = mg_frame_to_world(&s->frame, (k & 1) ? bb.maxx : bb.minx, (k & 2) ? bb.maxy : bb.miny,
                                          (k & 4) ? s->height : 0.0);
            double d = p.x * n.x + p.y * n.y + p.z * n.z;
            *lo = fmin(*lo, d);
            *hi = fmax(*hi, d);
        }
    }
}

#endif
