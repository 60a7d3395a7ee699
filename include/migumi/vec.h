/* migumi vec — small inline 2D/3D vector algebra shared by every module.
 * Header only; the types are those of common.h. */
#ifndef MIGUMI_VEC_H
#define MIGUMI_VEC_H

#include "migumi/common.h"

#include <math.h>

static inline mg_vec2 mg_v2(double x, double y) { return (mg_vec2){x, y}; }
static inline mg_vec2 mg_v2_add(mg_vec2 a, mg_vec2 b) { return (mg_vec2){a.x + b.x, a.y + b.y}; }
static inline mg_vec2 mg_v2_sub(mg_vec2 a, mg_vec2 b) { return (mg_vec2){a.x - b.x, a.y - b.y}; }
static inline mg_vec2 mg_v2_scale(mg_vec2 a, double s) { return (mg_vec2){a.x * s, a.y * s}; }
static inline double mg_v2_dot(mg_vec2 a, mg_vec2 b) { return a.x * b.x + a.y * b.y; }
static inline double mg_v2_cross(mg_vec2 a, mg_vec2 b) { return a.x * b.y - a.y * b.x; }
static inline double mg_v2_len(mg_vec2 a) { return sqrt(a.x * a.x + a.y * a.y); }

static inline mg_vec3 mg_v3(double x, double y, double z) { return (mg_vec3){x, y, z}; }
static inline mg_vec3 mg_v3_add(mg_vec3 a, mg_vec3 b) { return (mg_vec3){a.x + b.x, a.y + b.y, a.z + b.z}; }
static inline mg_vec3 mg_v3_sub(mg_vec3 a, mg_vec3 b) { return (mg_vec3){a.x - b.x, a.y - b.y, a.z - b.z}; }
static inline mg_vec3 mg_v3_scale(mg_vec3 a, double s) { return (mg_vec3){a.x * s, a.y * s, a.z * s}; }
static inline double mg_v3_dot(mg_vec3 a, mg_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static inline mg_vec3 mg_v3_cross(mg_vec3 a, mg_vec3 b)
{
    return (mg_vec3){a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
static inline double mg_v3_len(mg_vec3 a) { return sqrt(mg_v3_dot(a, a)); }
static inline mg_vec3 mg_v3_min(mg_vec3 a, mg_vec3 b) { return (mg_vec3){fmin(a.x, b.x), fmin(a.y, b.y), fmin(a.z, b.z)}; }
static inline mg_vec3 mg_v3_max(mg_vec3 a, mg_vec3 b) { return (mg_vec3){fmax(a.x, b.x), fmax(a.y, b.y), fmax(a.z, b.z)}; }
/* Component k (0, 1, 2 = x, y, z). */
static inline double mg_v3_get(mg_vec3 a, int k) { return k == 0 ? a.x : (k == 1 ? a.y : a.z); }
static inline void mg_v3_set(mg_vec3 *a, int k, double v)
{
    if (k == 0)
        a->x = v;
    else if (k == 1)
        a->y = v;
    else
        a->z = v;
}

/* qsort comparator of doubles, ascending. */
static inline int mg_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

#endif
