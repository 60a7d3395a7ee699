/* Private to src/view: building blocks of the page's data block. */
#ifndef MG_VIEW_DATA_H
#define MG_VIEW_DATA_H

#include "migumi/common.h"
#include "migumi/geom2.h"
#include "migumi/mxg.h"

#include <stdint.h>

/* The quantisation box: every embedded point is stored as three uint16 in [lo, hi]. */
typedef struct vw_qbox {
    mg_vec3 lo, hi;
} vw_qbox;

/* Loops of 3D points (flattened arcs): what the page draws as lines or fills. */
typedef struct vw_poly {
    double *p;        /* 3 * np coordinates */
    size_t np, capp;
    uint32_t *len;    /* points per loop */
    size_t nl, capl;
} vw_poly;

void vw_poly_free(vw_poly *p);
/* Append every loop of a 2D shape on frame f at height z (arcs flattened to chord error
 * tol). */
mg_status vw_poly_add_shape(vw_poly *p, const mg_shape *s, const mg_frame *f, double z, double tol,
                            mg_error *err);

/* JSON pieces (numbers with %.6g, strings escaped for a <script> block). */
void vw_json_str(mg_buf *b, const char *s);
void vw_json_num(mg_buf *b, double v);
void vw_base64(mg_buf *b, const unsigned char *data, size_t n);
/* {"n":[loop lengths],"p":"base64 of uint16 xyz"} */
void vw_json_poly(mg_buf *b, const vw_poly *p, const vw_qbox *q);
/* {"nv":..,"nt":..,"v":"base64 uint16 xyz","t":"base64 uint16 or uint32 indices"} */
void vw_json_mesh(mg_buf *b, const double *v, size_t nv, const uint32_t *t, size_t nt, const vw_qbox *q);

#endif
