/* MiGumi JSON import, stage 2: 2D sketches lowered to CSG trees of loop leaves in
 * millimetres (NULL result = the empty shape). */
#include "json_import.h"
#include "json_extras.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- 2D sketches (NULL result = the empty shape) ---- */

mg_status ji_oom(jctx *c)
{
    return mg_fail(c->err, MG_ERR_NOMEM, c->file, 0, 0, "out of memory");
}

/* A loop leaf; it must enclose some area (as in the .mxg language, with a 100x margin
 * for rounding): chord polygon plus the circular segments of the arcs, against the
 * loop's extent. */
static mg_status leaf(jctx *c, size_t i, const mg_vertex *v, size_t m, mg_csg **out)
{
    double area = 0, ext = 0;
    for (size_t k = 0; k < m; k++) {
        mg_vertex a = v[k], b = v[(k + 1) % m];
        ext = fmax(ext, fmax(fabs(a.x - v[0].x), fabs(a.y - v[0].y)));
        area += 0.5 * (a.x * b.y - b.x * a.y);
        if (a.bulge != 0.0) {
            double chord = hypot(b.x - a.x, b.y - a.y), th = 4.0 * atan(a.bulge), sh = sin(0.5 * th);
            if (sh != 0.0) {
                double r = chord / (2.0 * sh);
                area += 0.5 * r * r * (th - sin(th));
            }
        }
    }
    if (!(fabs(area) > 1e-10 * ext * ext) || !isfinite(area))
        return NFAIL(c, i, MG_ERR_INPUT, "%s: the shape encloses no area (or is too small or too large)",
                     c->nodes[i].type);
    *out = mg_csg_new_loop(v, m);
    return *out ? MG_OK : ji_oom(c);
}

mg_status ji_xform2(jctx *c, size_t i, mg_csg *t, const double A[2][2], mg_vec2 off)
{
    if (!t)
        return MG_OK;
    mg_error e;
    mg_error_clear(&e);
    if (mg_csg_transform(t, A, off, &e) != MG_OK)
        return NFAIL(c, i, e.code, "%s: %s", c->nodes[i].type, e.msg);
    return MG_OK;
}

mg_status ji_eval2d(jctx *c, size_t i, mg_csg **out);

static mg_status polyline(jctx *c, size_t i, mg_csg **out)
{
    if (ji_find_conn(c, i, "points", NULL) >= 0)
        return NFAIL(c, i, MG_ERR_UNSUPPORTED, "%s: 'points' must be literal data, not a connection",
                     c->nodes[i].type);
    json_t *pts = ji_untag(ji_find_data(c, i, "points", NULL));
    if (!pts)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: missing parameter 'points'", c->nodes[i].type);
    if (!json_is_array(pts))
        return NFAIL(c, i, MG_ERR_INPUT, "%s: 'points' must be a list of [x, y, bulge]", c->nodes[i].type);
    size_t n = json_array_size(pts);
    mg_vertex *v = calloc(n ? n : 1, sizeof *v);
    if (!v)
        return ji_oom(c);
    for (size_t k = 0; k < n; k++) {
        jval p;
        if (!ji_parse_jval(json_array_get(pts, k), &p) || p.n < 2 || p.n > 3) {
            free(v);
            return NFAIL(c, i, MG_ERR_INPUT, "%s: point %zu is not [x, y, bulge]", c->nodes[i].type, k);
        }
        v[k].x = p.v[0];
        v[k].y = p.v[1];
        v[k].bulge = p.n == 3 ? p.v[2] : 0.0;
        if (!isfinite(v[k].x) || !isfinite(v[k].y) || !isfinite(v[k].bulge)) {
            free(v);
            return NFAIL(c, i, MG_ERR_INPUT, "%s: point %zu is not finite", c->nodes[i].type, k);
        }
        double ab = fabs(v[k].bulge);
        if (ab > 1e6) { /* the .mxg language's limit */
            free(v);
            return NFAIL(c, i, MG_ERR_INPUT, "%s: point %zu: |bulge| %g exceeds 1e6", c->nodes[i].type, k, ab);
        }
    }
    /* Skip zero-length segments (a repeated vertex; also a last point equal to the first):
     * drop the segment's start vertex, the next one continues at the same place. */
    size_t m = n, dropped = 0;
    for (bool again = true; again && m > 1;) {
        again = false;
        for (size_t k = 0; k < m && m > 1; k++) {
            const mg_vertex *a = &v[k], *b = &v[(k + 1) % m];
            if (a->x == b->x && a->y == b->y) {
                memmove(&v[k], &v[k + 1], (m - k - 1) * sizeof *v);
                m--;
                dropped++;
                again = true;
                break;
            }
        }
    }
    if (dropped)
        mg_warn(c->warn, "node %s: %s: skipped %zu zero-length segment%s", c->nodes[i].id,
                c->nodes[i].type, dropped, dropped == 1 ? "" : "s");
    if (m < 2) {
        free(v);
        return NFAIL(c, i, MG_ERR_INPUT, "%s: needs at least 2 distinct points", c->nodes[i].type);
    }
    for (size_t k = 0; k < m; k++) {
        v[k].x *= c->unit;
        v[k].y *= c->unit;
    }
    mg_status s = leaf(c, i, v, m, out);
    free(v);
    return s;
}

static mg_status combine(jctx *c, size_t i, mg_csg_kind kind, mg_csg **out)
{
    const jnode *n = &c->nodes[i];
    mg_csg *res = mg_csg_new(kind);
    if (!res)
        return ji_oom(c);
    size_t seen = 0;
    bool empty = false;
    for (size_t k = 0; k < n->nin; k++) {
        const jconn *e = &c->conns[n->in[k]];
        if (strcmp(e->input, "expr") != 0)
            continue;
        seen++;
        mg_csg *kid = NULL;
        mg_status s = ji_eval2d(c, e->src, &kid);
        if (s != MG_OK) {
            mg_csg_free(res);
            return s;
        }
        if (!kid) {
            empty = true;
            continue;
        }
        if (mg_csg_add_kid(res, kid, NULL) != MG_OK) {
            mg_csg_free(res);
            return ji_oom(c);
        }
    }
    if (seen == 0) {
        mg_csg_free(res);
        return NFAIL(c, i, MG_ERR_INPUT, "%s: no inputs connected to 'expr'", n->type);
    }
    if ((kind == MG_CSG_INTERSECTION && empty) || res->nkids == 0) {
        mg_csg_free(res);
        *out = NULL;
        return MG_OK;
    }
    if (res->nkids == 1) { /* a one-input Union / Intersection is the identity */
        *out = res->kids[0];
        res->nkids = 0;
        mg_csg_free(res);
        return MG_OK;
    }
    *out = res;
    return MG_OK;
}

static mg_status difference(jctx *c, size_t i, mg_csg **out)
{
    size_t ia, ib;
    mg_status s = ji_get_input(c, i, "expr_0", "expr1", &ia);
    if (s == MG_OK)
        s = ji_get_input(c, i, "expr_1", "expr2", &ib);
    if (s != MG_OK)
        return s;
    mg_csg *a = NULL, *b = NULL;
    s = ji_eval2d(c, ia, &a);
    if (s == MG_OK)
        s = ji_eval2d(c, ib, &b);
    if (s != MG_OK || !a || !b) {
        mg_csg_free(b);
        *out = s == MG_OK ? a : NULL;
        if (s != MG_OK)
            mg_csg_free(a);
        return s;
    }
    mg_csg *d = mg_csg_new(MG_CSG_DIFFERENCE);
    if (!d || mg_csg_add_kid(d, a, NULL) != MG_OK) {
        if (!d)
            mg_csg_free(a);
        mg_csg_free(d);
        mg_csg_free(b);
        return ji_oom(c);
    }
    /* Difference(A, Union(B, C, ...)) is our n-ary difference A - B - C - ... */
    if (b->kind == MG_CSG_UNION) {
        for (size_t k = 0; k < b->nkids; k++) {
            if (mg_csg_add_kid(d, b->kids[k], NULL) != MG_OK) {
                for (size_t m = k + 1; m < b->nkids; m++)
                    mg_csg_free(b->kids[m]);
                b->nkids = 0;
                mg_csg_free(b);
                mg_csg_free(d);
                return ji_oom(c);
            }
        }
        b->nkids = 0;
        mg_csg_free(b);
    } else if (mg_csg_add_kid(d, b, NULL) != MG_OK) {
        mg_csg_free(d);
        return ji_oom(c);
    }
    *out = d;
    return MG_OK;
}

static mg_status eval2d_inner(jctx *c, size_t i, mg_csg **out)
{
    const char *t = c->nodes[i].type;
    double u = c->unit;
    mg_status s;
    *out = NULL;
    if (!strcmp(t, "Rectangle2D") || !strcmp(t, "Box2D")) {
        jval sz;
        if ((s = ji_get_num(c, i, "size", NULL, 2, &sz)) != MG_OK)
            return s;
        if (!(sz.v[0] > 0 && sz.v[1] > 0))
            return NFAIL(c, i, MG_ERR_INPUT, "%s: size must be positive, got [%g, %g]", t, sz.v[0], sz.v[1]);
        double w = 0.5 * sz.v[0] * u, h = 0.5 * sz.v[1] * u;
        mg_vertex v[4] = {{-w, -h, 0}, {w, -h, 0}, {w, h, 0}, {-w, h, 0}};
        return leaf(c, i, v, 4, out);
    }
    if (!strcmp(t, "Circle2D")) {
        double r;
        if ((s = ji_get_scalar(c, i, "radius", NULL, &r)) != MG_OK)
            return s;
        if (!(r > 0))
            return NFAIL(c, i, MG_ERR_INPUT, "Circle2D: radius must be positive, got %g", r);
        mg_vertex v[2] = {{-r * u, 0, 1}, {r * u, 0, 1}};
        return leaf(c, i, v, 2, out);
    }
    if (!strcmp(t, "Trapezoid2D")) {
        double r1, r2, h;
        if ((s = ji_get_scalar(c, i, "r1", NULL, &r1)) != MG_OK ||
            (s = ji_get_scalar(c, i, "r2", NULL, &r2)) != MG_OK ||
            (s = ji_get_scalar(c, i, "height", NULL, &h)) != MG_OK)
            return s;
        if (r1 < 0 || r2 < 0 || !(r1 + r2 > 0) || !(h > 0))
            return NFAIL(c, i, MG_ERR_INPUT, "Trapezoid2D: needs r1, r2 >= 0 (not both 0) and height > 0");
        mg_vertex v[4];
        size_t n = 0;
        v[n++] = (mg_vertex){-r1 * u, -h * u, 0};
        if (r1 > 0)
            v[n++] = (mg_vertex){r1 * u, -h * u, 0};
        v[n++] = (mg_vertex){r2 * u, h * u, 0};
        if (r2 > 0)
            v[n++] = (mg_vertex){-r2 * u, h * u, 0};
        return leaf(c, i, v, n, out);
    }
    if (!strcmp(t, "PolyLine2D") || !strcmp(t, "PolyArc2D"))
        return polyline(c, i, out);
    if (!strcmp(t, "NullExpression2D"))
        return MG_OK;
    if (!strcmp(t, "Union"))
        return combine(c, i, MG_CSG_UNION, out);
    if (!strcmp(t, "Intersection"))
        return combine(c, i, MG_CSG_INTERSECTION, out);
    if (!strcmp(t, "Difference"))
        return difference(c, i, out);
    if (!strcmp(t, "MarkerNode")) {
        size_t k;
        if ((s = ji_get_input(c, i, "expr", NULL, &k)) != MG_OK)
            return s;
        return ji_eval2d(c, k, out);
    }
    size_t k;
    if (!strcmp(t, "Complement") || !strcmp(t, "Translate2D") || !strcmp(t, "EulerRotate2D") ||
        !strcmp(t, "Scale2D") || !strcmp(t, "Dilate2D")) {
        if ((s = ji_get_input(c, i, "expr", NULL, &k)) != MG_OK)
            return s;
    } else {
        return ji_bad_type(c, i, "a 2D shape");
    }
    /* Parameters first, so a missing one is reported before the sub-tree is built. */
    jval p = {0, {0}};
    if (!strcmp(t, "Translate2D"))
        s = ji_get_num(c, i, "offset", "param", 2, &p);
    else if (!strcmp(t, "EulerRotate2D"))
        s = ji_get_num(c, i, "angle", "param", 1, &p);
    else if (!strcmp(t, "Scale2D"))
        s = ji_get_num(c, i, "scale", "param", 0, &p);
    else if (!strcmp(t, "Dilate2D"))
        s = ji_get_num(c, i, "k", NULL, 1, &p);
    if (s != MG_OK)
        return s;
    mg_csg *kid = NULL;
    if ((s = ji_eval2d(c, k, &kid)) != MG_OK)
        return s;
    if (!strcmp(t, "Complement")) {
        if (!kid)
            return NFAIL(c, i, MG_ERR_UNSUPPORTED, "Complement of an empty shape (the whole plane)");
        mg_csg *cm = mg_csg_new(MG_CSG_COMPLEMENT);
        if (!cm || mg_csg_add_kid(cm, kid, NULL) != MG_OK) {
            if (!cm)
                mg_csg_free(kid);
            mg_csg_free(cm);
            return ji_oom(c);
        }
        *out = cm;
        return MG_OK;
    }
    if (!strcmp(t, "Dilate2D")) {
        if (!kid)
            return MG_OK;
        mg_csg *off = mg_csg_new(MG_CSG_OFFSET);
        if (!off || mg_csg_add_kid(off, kid, NULL) != MG_OK) {
            if (!off)
                mg_csg_free(kid);
            mg_csg_free(off);
            return ji_oom(c);
        }
        off->amount = p.v[0] * u;
        *out = off;
        return MG_OK;
    }
    double A[2][2] = {{1, 0}, {0, 1}};
    mg_vec2 off = {0, 0};
    if (!strcmp(t, "Translate2D")) {
        off.x = p.v[0] * u;
        off.y = p.v[1] * u;
    } else if (!strcmp(t, "EulerRotate2D")) {
        /* GLSL convention: p_child = R(+a) p, i.e. the shape turns by -a. */
        double a = -p.v[0];
        A[0][0] = cos(a);
        A[0][1] = -sin(a);
        A[1][0] = sin(a);
        A[1][1] = cos(a);
    } else { /* Scale2D */
        if (p.n > 2 || p.v[0] == 0.0 || (p.n == 2 && p.v[1] == 0.0)) {
            mg_csg_free(kid);
            return NFAIL(c, i, MG_ERR_INPUT, "Scale2D: scale must be a non-zero number or 2-vector");
        }
        A[0][0] = p.v[0];
        A[1][1] = p.n == 2 ? p.v[1] : p.v[0];
    }
    if ((s = ji_xform2(c, i, kid, A, off)) != MG_OK) {
        mg_csg_free(kid);
        return s;
    }
    *out = kid;
    return MG_OK;
}

/* A profile our exporter evaluated (it had offset/erode/dilate/open/close, which MiGumi
 * lacks) carries its .mxg text in x-migumi.morph: restore that expression when it still
 * describes the geometry in the file (same area to 1e-6), so edits made in the editor win. */
static void restore_morph(jctx *c, size_t i, mg_csg **out)
{
    json_t *t = c->extra_morph ? json_object_get(c->extra_morph, c->nodes[i].id) : NULL;
    if (!json_is_string(t))
        return;
    mg_buf prog = {0};
    mg_buf_printf(&prog, "part p {\n  stock box(min = [0, 0, 0], max = [1, 1, 1])\n  cut c {\n"
                         "    plane origin [0, 0, 1] normal [0, 0, 1]\n    depth 1\n    profile %s\n  }\n}\n",
                  json_string_value(t));
    mg_joint *j = NULL;
    mg_shape a = {0}, b = {0};
    bool ok = !prog.failed && mg_mxg_parse(prog.data, prog.len, "x-migumi.morph", NULL, 0, &j, NULL) == MG_OK &&
              mg_csg_eval(*out, &a, NULL) == MG_OK && mg_csg_eval(j->parts[0].cuts[0].profile, &b, NULL) == MG_OK;
    if (ok) {
        double aa = mg_shape_area(&a), ab = mg_shape_area(&b);
        ok = fabs(aa - ab) <= 1e-6 * fmax(1.0, fabs(aa));
    }
    if (ok) {
        mg_csg_free(*out);
        *out = j->parts[0].cuts[0].profile;
        j->parts[0].cuts[0].profile = NULL;
    } else {
        mg_warn(c->warn, "node %s: the x-migumi morphology expression no longer matches the sketch; "
                "kept the sketch's loops", c->nodes[i].id);
    }
    mg_shape_free(&a);
    mg_shape_free(&b);
    mg_joint_free(j);
    mg_buf_free(&prog);
}

mg_status ji_eval2d(jctx *c, size_t i, mg_csg **out)
{
    mg_status s = ji_enter(c, i);
    if (s != MG_OK)
        return s;
    s = eval2d_inner(c, i, out);
    if (s == MG_OK)
        restore_morph(c, i, out);
    ji_leave(c, i);
    if (s != MG_OK) {
        mg_csg_free(*out);
        *out = NULL;
    }
    return s;
}
