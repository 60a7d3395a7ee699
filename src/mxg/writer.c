/* Writing the evaluated joint model back as .mxg text (docs/mxg-language.md).
 *
 * The output is deterministic (same model -> same bytes), always `units mm`, with every
 * number in its shortest round-trip decimal form, so that parsing it gives back a model
 * equal to the one written (mg_joint_equal, tolerance 1e-9). Params are already
 * evaluated into the geometry; they are listed as comments only. */
#include "migumi/mxg.h"
#include "writer_fmt.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- shared formatting helpers (also used by json_export.c) ---- */

void mx_fmt_double(char *buf, size_t cap, double v)
{
    if (v == 0.0) {
        snprintf(buf, cap, "0");
        return;
    }
    char tmp[40];
    int p = 1;
    for (; p <= 17; p++) {
        snprintf(tmp, sizeof tmp, "%.*g", p, v);
        if (strtod(tmp, NULL) == v)
            break;
    }
    /* %g switches to an exponent once the decimal exponent reaches the precision
     * (60 -> "6e+01"); below 1e17 write such numbers in fixed notation instead. */
    const char *e = strchr(tmp, 'e');
    if (e && e[1] == '+') {
        int x = atoi(e + 2);
        if (x < 17) {
            int dec = p - 1 - x;
            snprintf(tmp, sizeof tmp, "%.*f", dec > 0 ? dec : 0, v);
        }
    }
    /* Exponent: drop '+' and leading zeros ("1e+20" -> "1e20", "1e-05" -> "1e-5"). */
    char out[40];
    size_t o = 0;
    for (size_t i = 0; tmp[i] && o + 1 < sizeof out; i++) {
        out[o++] = tmp[i];
        if (tmp[i] == 'e') {
            i++;
            if (tmp[i] == '-')
                out[o++] = '-';
            else if (tmp[i] != '+')
                i--;
            while (tmp[i + 1] == '0' && tmp[i + 2] != '\0')
                i++;
        }
    }
    out[o] = '\0';
    snprintf(buf, cap, "%s", out);
}

void mx_buf_quoted(mg_buf *b, const char *s)
{
    mg_buf_append(b, "\"", 1);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        switch (*p) {
        case '"': mg_buf_append(b, "\\\"", 2); break;
        case '\\': mg_buf_append(b, "\\\\", 2); break;
        case '\n': mg_buf_append(b, "\\n", 2); break;
        case '\t': mg_buf_append(b, "\\t", 2); break;
        default:
            if (*p < 0x20 || *p == 0x7f)
                mg_buf_printf(b, "\\u%04X", (unsigned)*p);
            else
                mg_buf_append(b, p, 1);
        }
    }
    mg_buf_append(b, "\"", 1);
}

/* ---- the writer ---- */

typedef struct wctx {
    mg_buf *out;
    mg_error *err;
    mg_status st; /* first failure */
} wctx;

static void wfail_nonfinite(wctx *w)
{
    if (w->st == MG_OK)
        w->st = mg_fail(w->err, MG_ERR_INPUT, NULL, 0, 0,
                        "cannot write .mxg: the model holds a NaN or infinite number");
}

static void wnum(wctx *w, double v)
{
    if (!isfinite(v)) {
        wfail_nonfinite(w);
        v = 0;
    }
    char s[48];
    mx_fmt_double(s, sizeof s, v);
    mg_buf_printf(w->out, "%s", s);
}

/* A coordinate or length: the reader accepts at most +-MG_MAX_LENGTH mm, so a model that a
 * command grew past it (an optimised cut on a 1 km profile) is refused here, clearly,
 * instead of written as text that cannot be read back. */
static void wlen(wctx *w, double v)
{
    if (isfinite(v) && !(fabs(v) <= MG_MAX_LENGTH) && w->st == MG_OK)
        w->st = mg_fail(w->err, MG_ERR_INPUT, NULL, 0, 0,
                        "cannot write .mxg: a coordinate of %.3f mm exceeds the limit of +-%.0f mm "
                        "that the reader accepts", v, MG_MAX_LENGTH);
    wnum(w, v);
}

static void wvec(wctx *w, mg_vec3 v)
{
    mg_buf_append(w->out, "[", 1);
    wlen(w, v.x);
    mg_buf_append(w->out, ", ", 2);
    wlen(w, v.y);
    mg_buf_append(w->out, ", ", 2);
    wlen(w, v.z);
    mg_buf_append(w->out, "]", 1);
}

static bool is_ident(const char *s)
{
    if (!s || !*s)
        return false;
    if (!((*s >= 'A' && *s <= 'Z') || (*s >= 'a' && *s <= 'z') || *s == '_'))
        return false;
    for (const char *p = s + 1; *p; p++)
        if (!((*p >= 'A' && *p <= 'Z') || (*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') ||
              *p == '_'))
            return false;
    return true;
}

static void wident(wctx *w, const char *what, const char *s)
{
    if (!is_ident(s)) {
        if (w->st == MG_OK)
            w->st = mg_fail(w->err, MG_ERR_UNSUPPORTED, NULL, 0, 0,
                            "cannot write .mxg: %s name '%s' is not an identifier "
                            "([A-Za-z_][A-Za-z0-9_]*)",
                            what, s ? s : "");
        return;
    }
    mg_buf_printf(w->out, "%s", s);
}

static void windent(wctx *w, int n)
{
    for (int i = 0; i < n; i++)
        mg_buf_append(w->out, "  ", 2);
}

static void wprofile(wctx *w, const mg_csg *c, int ind);

static void wkids(wctx *w, const char *fn, const mg_csg *c, size_t from, size_t to, int ind)
{
    mg_buf_printf(w->out, "%s(\n", fn);
    for (size_t i = from; i < to; i++) {
        windent(w, ind + 1);
        wprofile(w, c->kids[i], ind + 1);
        mg_buf_printf(w->out, "%s\n", i + 1 < to ? "," : "");
    }
    windent(w, ind);
    mg_buf_append(w->out, ")", 1);
}

/* xor with more than two operands is written as nested binary xors (same set). */
static void wxor(wctx *w, const mg_csg *c, size_t n, int ind)
{
    if (n == 1) {
        wprofile(w, c->kids[0], ind);
        return;
    }
    mg_buf_printf(w->out, "xor(\n");
    windent(w, ind + 1);
    wxor(w, c, n - 1, ind + 1);
    mg_buf_printf(w->out, ",\n");
    windent(w, ind + 1);
    wprofile(w, c->kids[n - 1], ind + 1);
    mg_buf_printf(w->out, "\n");
    windent(w, ind);
    mg_buf_append(w->out, ")", 1);
}

static void wprofile(wctx *w, const mg_csg *c, int ind)
{
    if (w->st != MG_OK)
        return;
    if (!c) {
        w->st = mg_fail(w->err, MG_ERR_INPUT, NULL, 0, 0, "cannot write .mxg: missing profile");
        return;
    }
    switch (c->kind) {
    case MG_CSG_LOOP:
        if (c->loop.n < 2) {
            w->st = mg_fail(w->err, MG_ERR_INPUT, NULL, c->line, c->col,
                            "cannot write .mxg: a loop with %zu vertices", c->loop.n);
            return;
        }
        mg_buf_append(w->out, "polyarc([", 9);
        for (size_t i = 0; i < c->loop.n; i++) {
            if (i)
                mg_buf_append(w->out, ", ", 2);
            mg_buf_append(w->out, "[", 1);
            wlen(w, c->loop.v[i].x);
            mg_buf_append(w->out, ", ", 2);
            wlen(w, c->loop.v[i].y);
            mg_buf_append(w->out, ", ", 2);
            wnum(w, c->loop.v[i].bulge);
            mg_buf_append(w->out, "]", 1);
        }
        mg_buf_append(w->out, "])", 2);
        return;
    case MG_CSG_UNION:
    case MG_CSG_INTERSECTION:
    case MG_CSG_DIFFERENCE:
        if (c->nkids == 0) {
            w->st = mg_fail(w->err, MG_ERR_INPUT, NULL, c->line, c->col,
                            "cannot write .mxg: %s() without operands", mg_csg_kind_name(c->kind));
            return;
        }
        if (c->nkids == 1) { /* the language reads f(a) as a */
            wprofile(w, c->kids[0], ind);
            return;
        }
        wkids(w, mg_csg_kind_name(c->kind), c, 0, c->nkids, ind);
        return;
    case MG_CSG_XOR:
        if (c->nkids == 0) {
            w->st = mg_fail(w->err, MG_ERR_INPUT, NULL, c->line, c->col,
                            "cannot write .mxg: xor() without operands");
            return;
        }
        wxor(w, c, c->nkids, ind);
        return;
    case MG_CSG_COMPLEMENT:
    case MG_CSG_OFFSET:
    case MG_CSG_ERODE:
    case MG_CSG_DILATE:
    case MG_CSG_OPEN:
    case MG_CSG_CLOSE:
        if (c->nkids != 1) {
            w->st = mg_fail(w->err, MG_ERR_INPUT, NULL, c->line, c->col,
                            "cannot write .mxg: %s() needs exactly one operand",
                            mg_csg_kind_name(c->kind));
            return;
        }
        mg_buf_printf(w->out, "%s(\n", mg_csg_kind_name(c->kind));
        windent(w, ind + 1);
        wprofile(w, c->kids[0], ind + 1);
        if (c->kind != MG_CSG_COMPLEMENT) {
            mg_buf_append(w->out, ",\n", 2);
            windent(w, ind + 1);
            wlen(w, c->amount);
        }
        mg_buf_append(w->out, "\n", 1);
        windent(w, ind);
        mg_buf_append(w->out, ")", 1);
        return;
    }
    w->st = mg_fail(w->err, MG_ERR_INTERNAL, NULL, 0, 0, "cannot write .mxg: unknown CSG node kind");
}

mg_status mx_mxg_profile_text(const mg_csg *c, mg_buf *out, mg_error *err)
{
    wctx w = {out, err, MG_OK};
    wprofile(&w, c, 0);
    if (w.st == MG_OK && out->failed)
        w.st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    return w.st;
}

static void wstock(wctx *w, const mg_stock *s)
{
    switch (s->kind) {
    case MG_STOCK_BOX:
        mg_buf_printf(w->out, "  stock box(min = ");
        wvec(w, s->min);
        mg_buf_printf(w->out, ", max = ");
        wvec(w, s->max);
        mg_buf_printf(w->out, ")\n");
        return;
    case MG_STOCK_CYLINDER:
        mg_buf_printf(w->out, "  stock cylinder(base = ");
        wvec(w, s->base);
        mg_buf_printf(w->out, ", axis = ");
        wvec(w, s->axis);
        mg_buf_printf(w->out, ", radius = ");
        wlen(w, s->radius);
        mg_buf_printf(w->out, ", length = ");
        wlen(w, s->length);
        mg_buf_printf(w->out, ")\n");
        return;
    case MG_STOCK_EXTRUDE:
        mg_buf_printf(w->out, "  stock extrude(origin = ");
        wvec(w, s->frame.origin);
        mg_buf_printf(w->out, ", normal = ");
        wvec(w, s->frame.n);
        mg_buf_printf(w->out, ", height = ");
        wlen(w, s->height);
        mg_buf_printf(w->out, ",\n    profile = ");
        wprofile(w, s->profile, 2);
        mg_buf_printf(w->out, ")\n");
        return;
    }
    if (w->st == MG_OK)
        w->st = mg_fail(w->err, MG_ERR_INTERNAL, NULL, 0, 0, "cannot write .mxg: unknown stock kind");
}

/* Rotation matrix -> unit axis and angle in degrees, through a quaternion (Shepperd's
 * method: the largest of w, x, y, z is computed from the diagonal), which is accurate
 * near 0 and near 180 degrees. Returns false for the identity. */
static bool rot_axis_angle(const double R[3][3], mg_vec3 *axis, double *deg)
{
    double tr = R[0][0] + R[1][1] + R[2][2];
    double q[4]; /* w, x, y, z */
    if (tr >= R[0][0] && tr >= R[1][1] && tr >= R[2][2]) {
        double s = sqrt(fmax(0.0, 1.0 + tr)) * 2.0; /* 4w */
        q[0] = 0.25 * s;
        q[1] = (R[2][1] - R[1][2]) / s;
        q[2] = (R[0][2] - R[2][0]) / s;
        q[3] = (R[1][0] - R[0][1]) / s;
    } else if (R[0][0] >= R[1][1] && R[0][0] >= R[2][2]) {
        double s = sqrt(fmax(0.0, 1.0 + R[0][0] - R[1][1] - R[2][2])) * 2.0; /* 4x */
        q[0] = (R[2][1] - R[1][2]) / s;
        q[1] = 0.25 * s;
        q[2] = (R[0][1] + R[1][0]) / s;
        q[3] = (R[0][2] + R[2][0]) / s;
    } else if (R[1][1] >= R[2][2]) {
        double s = sqrt(fmax(0.0, 1.0 + R[1][1] - R[0][0] - R[2][2])) * 2.0; /* 4y */
        q[0] = (R[0][2] - R[2][0]) / s;
        q[1] = (R[0][1] + R[1][0]) / s;
        q[2] = 0.25 * s;
        q[3] = (R[1][2] + R[2][1]) / s;
    } else {
        double s = sqrt(fmax(0.0, 1.0 + R[2][2] - R[0][0] - R[1][1])) * 2.0; /* 4z */
        q[0] = (R[1][0] - R[0][1]) / s;
        q[1] = (R[0][2] + R[2][0]) / s;
        q[2] = (R[1][2] + R[2][1]) / s;
        q[3] = 0.25 * s;
    }
    if (q[0] < 0) /* the same rotation with an angle in [0, 180] */
        for (int i = 0; i < 4; i++)
            q[i] = -q[i];
    double vn = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(vn > 0.0))
        return false;
    axis->x = q[1] / vn;
    axis->y = q[2] / vn;
    axis->z = q[3] / vn;
    *deg = 2.0 * atan2(vn, q[0]) * (180.0 / MG_PI);
    return *deg != 0.0;
}

static bool family_ok(const char *f)
{
    return f && (!strcmp(f, "splice") || !strcmp(f, "corner") || !strcmp(f, "cross") || !strcmp(f, "other"));
}

mg_status mg_mxg_write(const mg_joint *j, mg_buf *out, mg_error *err)
{
    if (!j || !out)
        return mg_fail(err, MG_ERR_INTERNAL, NULL, 0, 0, "mg_mxg_write: NULL argument");
    wctx w = {out, err, MG_OK};
    size_t start = out->len;

    mg_buf_printf(out, "# MiGumi joint, written by migumi %s: the evaluated model, lengths in mm.\n",
                  mg_version());
    if (j->units_inch)
        mg_buf_printf(out, "# (the source was written in inches; converted to mm)\n");
    mg_buf_printf(out, "units mm\ntool radius ");
    wlen(&w, j->tool_radius);
    for (size_t b = 1; b < j->nbits && b < MG_MAX_BITS; b++) {
        mg_buf_printf(out, ", ");
        wlen(&w, j->bits[b]);
    }
    mg_buf_printf(out, "\n");
    if (j->nparams) {
        mg_buf_printf(out, "\n# Params of the source, already evaluated into the geometry below:\n");
        for (size_t i = 0; i < j->nparams; i++) {
            const mg_param *p = &j->params[i];
            char num[48];
            if (isfinite(p->value))
                mx_fmt_double(num, sizeof num, p->value);
            else
                snprintf(num, sizeof num, "(a vector)");
            char name[80];
            snprintf(name, sizeof name, "%s", p->name ? p->name : "?");
            for (char *c = name; *c; c++)
                if (*c == '\n' || *c == '\r')
                    *c = ' ';
            mg_buf_printf(out, "#   param %s = %s%s\n", name, num, p->overridden ? "  (overridden)" : "");
        }
    }

    const mg_meta *m = &j->meta;
    bool any_meta = m->name || m->japanese || m->family || m->source || m->description;
    if (any_meta) {
        mg_buf_printf(out, "\njoint ");
        mx_buf_quoted(out, m->name ? m->name : "");
        mg_buf_printf(out, " {\n");
        if (m->japanese) {
            mg_buf_printf(out, "  japanese ");
            mx_buf_quoted(out, m->japanese);
            mg_buf_printf(out, "\n");
        }
        if (m->family && *m->family) {
            if (!family_ok(m->family) && w.st == MG_OK)
                w.st = mg_fail(err, MG_ERR_UNSUPPORTED, NULL, 0, 0,
                               "cannot write .mxg: joint family '%s' is not splice, corner, cross or other", m->family);
            mg_buf_printf(out, "  family %s\n", m->family);
        }
        if (m->source) {
            mg_buf_printf(out, "  source ");
            mx_buf_quoted(out, m->source);
            mg_buf_printf(out, "\n");
        }
        if (m->description) {
            mg_buf_printf(out, "  description ");
            mx_buf_quoted(out, m->description);
            mg_buf_printf(out, "\n");
        }
        mg_buf_printf(out, "}\n");
    }

    /* `allow end_grain` once at the top when every part has it, else in each part */
    size_t nallow = 0;
    for (size_t i = 0; i < j->nparts; i++)
        nallow += j->parts[i].allow_end_grain;
    bool allow_all = j->nparts > 0 && nallow == j->nparts;
    if (allow_all)
        mg_buf_printf(out, "\nallow end_grain\n");

    for (size_t i = 0; i < j->nparts && w.st == MG_OK; i++) {
        const mg_part *p = &j->parts[i];
        mg_buf_printf(out, "\npart ");
        wident(&w, "part", p->name);
        mg_buf_printf(out, " {\n");
        wstock(&w, &p->stock);
        if (p->allow_end_grain && !allow_all)
            mg_buf_printf(out, "  allow end_grain\n");
        for (size_t k = 0; k < p->ncuts && w.st == MG_OK; k++) {
            const mg_cut *c = &p->cuts[k];
            mg_buf_printf(out, "  cut ");
            wident(&w, "cut", c->name);
            mg_buf_printf(out, " {\n    plane origin ");
            wvec(&w, c->frame.origin);
            mg_buf_printf(out, " normal ");
            wvec(&w, c->frame.n);
            mg_buf_printf(out, "\n    depth ");
            wlen(&w, c->depth);
            mg_buf_printf(out, "\n");
            if (!isnan(c->radius)) {
                mg_buf_printf(out, "    radius ");
                wlen(&w, c->radius);
                mg_buf_printf(out, "\n");
            }
            mg_buf_printf(out, "    profile ");
            wprofile(&w, c->profile, 2);
            mg_buf_printf(out, "\n  }\n");
        }
        mg_buf_printf(out, "}\n");
    }

    if (j->nstates && w.st == MG_OK) {
        mg_buf_printf(out, "\nassembly {\n");
        for (size_t s = 0; s < j->nstates && w.st == MG_OK; s++) {
            const mg_state *st = &j->states[s];
            mg_buf_printf(out, "  state ");
            wnum(&w, st->key);
            mg_buf_printf(out, " {\n");
            for (size_t k = 0; k < st->nmoves && w.st == MG_OK; k++) {
                const mg_placement *pl = &st->moves[k];
                if (pl->part >= j->nparts) {
                    w.st = mg_fail(err, MG_ERR_INTERNAL, NULL, 0, 0,
                                   "cannot write .mxg: state move names part %zu of %zu", pl->part,
                                   j->nparts);
                    break;
                }
                const char *name = j->parts[pl->part].name;
                mg_vec3 axis;
                double deg;
                if (rot_axis_angle(pl->x.rot, &axis, &deg)) {
                    mg_buf_printf(out, "    rotate ");
                    wident(&w, "part", name);
                    mg_buf_printf(out, " about ");
                    wvec(&w, axis);
                    mg_buf_printf(out, " by ");
                    wnum(&w, deg);
                    mg_buf_printf(out, "\n");
                }
                if (pl->x.t.x != 0.0 || pl->x.t.y != 0.0 || pl->x.t.z != 0.0) {
                    mg_buf_printf(out, "    move ");
                    wident(&w, "part", name);
                    mg_buf_printf(out, " by ");
                    wvec(&w, pl->x.t);
                    mg_buf_printf(out, "\n");
                }
            }
            mg_buf_printf(out, "  }\n");
        }
        mg_buf_printf(out, "}\n");
    }

    if (w.st == MG_OK && out->failed)
        w.st = mg_fail(err, MG_ERR_NOMEM, NULL, 0, 0, "out of memory");
    if (w.st != MG_OK) {
        out->len = start;
        if (out->data && out->cap > start)
            out->data[start] = '\0';
    }
    return w.st;
}

mg_status mg_mxg_save(const mg_joint *j, const char *path, mg_error *err)
{
    mg_buf b = {0};
    mg_status s = mg_mxg_write(j, &b, err);
    if (s == MG_OK)
        s = mg_write_file_atomic(path, b.data ? b.data : "", b.len, err);
    else if (err && !err->file[0])
        snprintf(err->file, sizeof err->file, "%s", path); /* name the output */
    mg_buf_free(&b);
    return s;
}
