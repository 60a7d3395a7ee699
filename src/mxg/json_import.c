/* MiGumi editor JSON -> joint model (docs/json-interop.md; the format itself is described
 * in the shared docs/migumi-json.md).
 *
 * The node graph is evaluated symbolically: parameter sockets (connection beats data),
 * 2D sketches lowered to loop leaves in millimetres, parts recognised as
 * Difference(stock LHF, cut LHFs), RegisterState placement trees turned into rigid
 * placements. All state lives in one context struct; nothing global. */
#include "json_import.h"
#include "json_extras.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- states ---- */

typedef struct jplace {
    const char *name;
    size_t node; /* the NamedGeometry */
    mg_xform x;  /* assembled -> world */
} jplace;

typedef struct jstate {
    double key;
    size_t node;
    jplace *pl;
    size_t n, cap;
} jstate;

static mg_status walk_state(jctx *c, size_t i, mg_xform W, jstate *st)
{
    mg_status s = ji_enter(c, i);
    if (s != MG_OK)
        return s;
    if (ji_is(c, i, "Union")) {
        for (size_t k = 0; k < c->nodes[i].nin && s == MG_OK; k++) {
            const jconn *e = &c->conns[c->nodes[i].in[k]];
            if (strcmp(e->input, "expr") == 0)
                s = walk_state(c, e->src, W, st);
        }
    } else if (ji_is(c, i, "Translate3D") || ji_is(c, i, "EulerRotate3D")) {
        bool tr = ji_is(c, i, "Translate3D");
        jval p;
        size_t kid = 0;
        s = ji_get_num(c, i, tr ? "offset" : "angles", "param", 3, &p);
        if (s == MG_OK)
            s = ji_get_input(c, i, "expr", NULL, &kid);
        if (s == MG_OK) {
            mg_xform a;
            if (tr) { /* A = [I | +t] */
                a = mg_xform_identity();
                a.t = (mg_vec3){p.v[0] * c->unit, p.v[1] * c->unit, p.v[2] * c->unit};
            } else { /* A = [Rz(-rz) Ry(-ry) Rx(-rx) | 0], the transpose of the shape rotation */
                mg_xform r = ji_euler_shape(p.v[0], p.v[1], p.v[2]);
                a = mg_xform_inverse(&r);
            }
            W = mg_xform_compose(&W, &a); /* W = A1 A2 ... Ak, outermost first */
            s = walk_state(c, kid, W, st);
        }
    } else if (ji_is(c, i, "NamedGeometry")) {
        const char *name;
        s = ji_get_str(c, i, "name", &name);
        if (s == MG_OK) {
            if (st->n == st->cap) {
                size_t nc = st->cap ? 2 * st->cap : 4;
                jplace *np = realloc(st->pl, nc * sizeof *np);
                if (!np) {
                    ji_leave(c, i);
                    return ji_oom(c);
                }
                st->pl = np;
                st->cap = nc;
            }
            st->pl[st->n++] = (jplace){name, i, mg_xform_inverse(&W)};
        }
    } else {
        s = ji_is_known(c->nodes[i].type)
                ? NFAIL(c, i, MG_ERR_INPUT, "node type '%s' is not allowed in a RegisterState tree "
                        "(only Union, Translate3D, EulerRotate3D, NamedGeometry)", c->nodes[i].type)
                : ji_bad_type(c, i, "a placement");
    }
    ji_leave(c, i);
    return s;
}

static char *extra_str(json_t *o, const char *k)
{
    json_t *v = json_object_get(o, k);
    return json_is_string(v) ? mg_strdup(json_string_value(v)) : NULL;
}

static void apply_extras(jctx *c, json_t *x, mg_joint *j)
{
    if (!json_is_object(x))
        return;
    json_t *u = json_object_get(x, MG_JX_UNIT);
    if (json_is_number(u) && fabs(json_number_value(u) - c->unit) > 1e-12 * c->unit)
        mg_warn(c->warn, "the file was exported with 1 unit = %g mm; importing with %g mm",
                json_number_value(u), c->unit);
    json_t *m = json_object_get(x, MG_JX_JOINT);
    if (json_is_object(m)) {
        j->meta.name = extra_str(m, "name");
        j->meta.japanese = extra_str(m, "japanese");
        j->meta.family = extra_str(m, "family");
        const char *fam = j->meta.family;
        if (fam && strcmp(fam, "splice") && strcmp(fam, "corner") && strcmp(fam, "cross") && strcmp(fam, "other")) {
            mg_warn(c->warn, "x-migumi: unknown joint family '%s' ignored (splice, corner, cross, other)", fam);
            free(j->meta.family);
            j->meta.family = NULL;
        }
        j->meta.source = extra_str(m, "source");
        j->meta.description = extra_str(m, "description");
    }
    json_t *tr = json_object_get(x, MG_JX_TOOL);
    if (json_is_number(tr) && json_number_value(tr) > 0 && isfinite(json_number_value(tr)))
        j->tool_radius = json_number_value(tr);
    json_t *bl = json_object_get(x, MG_JX_BITS);
    for (size_t b = 0; json_is_array(bl) && b < json_array_size(bl) && b < MG_MAX_BITS; b++) {
        double v = json_number_value(json_array_get(bl, b));
        if (!(v > 0) || !isfinite(v))
            break;
        j->bits[j->nbits++] = v;
    }
    if (j->nbits)
        j->bits[0] = j->tool_radius;
    j->units_inch = json_is_true(json_object_get(x, MG_JX_INCH));
    json_t *ps = json_object_get(x, MG_JX_PARAMS);
    size_t np = json_array_size(ps);
    if (np) {
        j->params = calloc(np, sizeof *j->params);
        for (size_t k = 0; j->params && k < np; k++) {
            json_t *p = json_array_get(ps, k);
            json_t *nm = json_object_get(p, "name"), *v = json_object_get(p, "value");
            if (!json_is_string(nm) || !json_is_number(v))
                continue;
            char *s = mg_strdup(json_string_value(nm));
            if (!s)
                continue;
            j->params[j->nparams].name = s;
            j->params[j->nparams].value = json_number_value(v);
            j->params[j->nparams].overridden = json_is_true(json_object_get(p, "overridden"));
            j->nparams++;
        }
    }
    json_t *cuts = json_object_get(x, MG_JX_CUTS);
    c->extra_cuts = json_is_object(cuts) ? cuts : NULL;
    json_t *morph = json_object_get(x, MG_JX_MORPH);
    c->extra_morph = json_is_object(morph) ? morph : NULL;
    json_t *eg = json_object_get(x, MG_JX_END_GRAIN);
    c->extra_end_grain = json_is_array(eg) ? eg : NULL;
}

/* whether x-migumi.allow_end_grain names the part registered as json_name */
static bool extra_allows_end_grain(const jctx *c, const char *json_name)
{
    for (size_t k = 0; c->extra_end_grain && k < json_array_size(c->extra_end_grain); k++) {
        json_t *v = json_array_get(c->extra_end_grain, k);
        if (json_is_string(v) && strcmp(json_string_value(v), json_name) == 0)
            return true;
    }
    return false;
}

static int state_cmp(const void *a, const void *b)
{
    const jstate *x = a, *y = b;
    if (x->key < y->key)
        return -1;
    if (x->key > y->key)
        return 1;
    return x->node < y->node ? -1 : x->node > y->node;
}

static mg_status build_states(jctx *c, mg_joint *j, const jpart *parts)
{
    mg_status s = MG_OK;
    jstate *st = NULL;
    size_t ns = 0;
    for (size_t i = 0; i < c->nnodes; i++)
        if (ji_is(c, i, "RegisterState") && !c->nodes[i].has_out)
            ns++;
    if (ns == 0) {
        mg_warn(c->warn, "no RegisterState: MiGumi would draw none of the parts");
        return MG_OK;
    }
    st = calloc(ns, sizeof *st);
    if (!st)
        return ji_oom(c);
    size_t k = 0;
    for (size_t i = 0; i < c->nnodes && s == MG_OK; i++) {
        if (!ji_is(c, i, "RegisterState") || c->nodes[i].has_out)
            continue;
        jstate *x = &st[k++];
        x->node = i;
        size_t e = 0;
        s = ji_get_scalar(c, i, "state", NULL, &x->key);
        if (s == MG_OK)
            s = ji_get_input(c, i, "expr", NULL, &e);
        if (s == MG_OK && (s = ji_enter(c, i)) == MG_OK) {
            s = walk_state(c, e, mg_xform_identity(), x);
            ji_leave(c, i);
        }
        for (size_t p = 0; s == MG_OK && p < x->n; p++) {
            bool found = false;
            for (size_t q = 0; q < j->nparts; q++)
                found |= strcmp(parts[q].json_name, x->pl[p].name) == 0;
            if (!found)
                s = NFAIL(c, x->pl[p].node, MG_ERR_INPUT, "NamedGeometry: no part named '%s'", x->pl[p].name);
        }
    }
    if (s == MG_OK) {
        qsort(st, ns, sizeof *st, state_cmp);
        /* Duplicate keys: the later RegisterState (in nodes[] order) wins. */
        size_t w = 0;
        for (size_t r = 0; r < ns; r++) {
            if (w > 0 && st[w - 1].key == st[r].key) {
                mg_warn(c->warn, "node %s: state %g registered twice; the later one wins",
                        c->nodes[st[r].node].id, st[r].key);
                free(st[w - 1].pl);
                st[w - 1] = st[r];
            } else {
                st[w++] = st[r];
            }
        }
        ns = w;
        size_t a = 0; /* the assembled state: 0 if present, else the smallest key */
        for (size_t r = 0; r < ns; r++)
            if (st[r].key == 0.0)
                a = r;
        for (size_t p = 0; p < st[a].n; p++)
            if (!mg_xform_is_identity(&st[a].pl[p].x, 1e-9))
                mg_warn(c->warn, "node %s: part '%s' is not in identity placement in the assembled "
                        "state %g; placement ignored", c->nodes[st[a].pl[p].node].id, st[a].pl[p].name,
                        st[a].key);
        if (st[a].key != 0.0)
            mg_warn(c->warn, "no state 0; state %g is taken as the assembled state", st[a].key);
        j->states = calloc(ns, sizeof *j->states);
        if (!j->states)
            s = ji_oom(c);
        for (size_t r = 0; r < ns && s == MG_OK; r++) {
            if (r == a)
                continue;
            if (!(st[r].key > 0))
                s = NFAIL(c, st[r].node, MG_ERR_UNSUPPORTED, "state %g: keys below the assembled "
                          "state 0 are not supported", st[r].key);
            if (s != MG_OK)
                break;
            mg_state *m = &j->states[j->nstates++];
            m->key = st[r].key;
            m->moves = calloc(st[r].n ? st[r].n : 1, sizeof *m->moves);
            if (!m->moves) {
                s = ji_oom(c);
                break;
            }
            for (size_t p = 0; p < st[r].n; p++) {
                size_t q = 0;
                while (strcmp(parts[q].json_name, st[r].pl[p].name) != 0)
                    q++;
                if (mg_xform_is_identity(&st[r].pl[p].x, 1e-12))
                    continue;
                size_t dup = m->nmoves;
                for (size_t d = 0; d < m->nmoves; d++)
                    if (m->moves[d].part == q)
                        dup = d;
                if (dup < m->nmoves)
                    mg_warn(c->warn, "state %g shows part '%s' twice; the later one wins", m->key,
                            st[r].pl[p].name);
                else
                    m->nmoves++;
                m->moves[dup] = (mg_placement){q, st[r].pl[p].x};
            }
        }
        /* Parts never shown. */
        for (size_t q = 0; q < j->nparts && s == MG_OK; q++) {
            bool shown = false;
            for (size_t r = 0; r < ns; r++)
                for (size_t p = 0; p < st[r].n; p++)
                    shown |= strcmp(st[r].pl[p].name, parts[q].json_name) == 0;
            if (!shown)
                mg_warn(c->warn, "part '%s' is in no RegisterState (MiGumi would not draw it)",
                        parts[q].json_name);
        }
    }
    for (size_t r = 0; r < ns; r++)
        free(st[r].pl);
    free(st);
    return s;
}

/* Line and column (1-based) of a JSON syntax error. jansson leaves the column at 0 or -1
 * for some errors (an empty file, a byte that is not UTF-8), so the column comes from the
 * byte position where it does not give one. */
static void json_error_where(const char *text, size_t len, const json_error_t *je, int *line, int *col)
{
    size_t pos = je->position > 0 ? (size_t)je->position : 0;
    if (pos > len)
        pos = len;
    int l = 1;
    size_t bol = 0;
    for (size_t i = 0; i < pos; i++)
        if (text[i] == '\n')
            l++, bol = i + 1;
    *line = je->line > 0 ? je->line : l;
    *col = je->column > 0 ? je->column : (int)(pos - bol) + (pos > bol && pos == len ? 0 : 1);
    if (*col < 1)
        *col = 1;
}

/* Every coordinate and length of the imported model within +-MG_MAX_LENGTH mm, the range
 * the .mxg reader accepts (so that an imported model can always be written and read). A
 * value that the unit conversion puts a rounding error past the limit is set to it. */
static bool in_range(double *v)
{
    if (fabs(*v) <= MG_MAX_LENGTH)
        return true;
    if (!(fabs(*v) <= MG_MAX_LENGTH * (1 + 1e-9)))
        return false;
    *v = copysign(MG_MAX_LENGTH, *v);
    return true;
}

static bool v3_in_range(mg_vec3 *v)
{
    return in_range(&v->x) && in_range(&v->y) && in_range(&v->z);
}

static bool csg_in_range(mg_csg *k)
{
    if (!k)
        return true;
    if (!in_range(&k->amount))
        return false;
    for (size_t i = 0; i < k->loop.n; i++)
        if (!in_range(&k->loop.v[i].x) || !in_range(&k->loop.v[i].y))
            return false;
    for (size_t i = 0; i < k->nkids; i++)
        if (!csg_in_range(k->kids[i]))
            return false;
    return true;
}

static mg_status check_ranges(jctx *c, mg_joint *j)
{
    for (size_t p = 0; p < j->nparts; p++) {
        mg_part *P = &j->parts[p];
        mg_stock *S = &P->stock;
        bool ok = v3_in_range(&S->min) && v3_in_range(&S->max) && v3_in_range(&S->base) &&
                  v3_in_range(&S->frame.origin) && in_range(&S->radius) && in_range(&S->length) &&
                  in_range(&S->height) && csg_in_range(S->profile);
        for (size_t k = 0; ok && k < P->ncuts; k++) {
            mg_cut *C = &P->cuts[k];
            ok = v3_in_range(&C->frame.origin) && in_range(&C->depth) &&
                 !(fabs(C->radius) > MG_MAX_RADIUS) && csg_in_range(C->profile);
        }
        if (!ok)
            return mg_fail(c->err, MG_ERR_INPUT, c->file, 0, 0,
                           "part '%s': a coordinate or length exceeds the limit of +-%.0f mm",
                           P->name ? P->name : "?", MG_MAX_LENGTH);
    }
    for (size_t s = 0; s < j->nstates; s++)
        for (size_t m = 0; m < j->states[s].nmoves; m++)
            if (!v3_in_range(&j->states[s].moves[m].x.t))
                return mg_fail(c->err, MG_ERR_INPUT, c->file, 0, 0,
                               "state %g: a move exceeds the limit of +-%.0f mm", j->states[s].key,
                               MG_MAX_LENGTH);
    return MG_OK;
}

mg_json_options mg_json_options_default(void)
{
    return (mg_json_options){.unit_mm = 30};
}

mg_status mg_json_import(const char *text, size_t len, const char *filename,
                         const mg_json_options *opt, mg_joint **out, mg_warnings *warn, mg_error *err)
{
    *out = NULL;
    jctx c;
    memset(&c, 0, sizeof c);
    c.file = filename;
    c.unit = (opt && opt->unit_mm > 0 && isfinite(opt->unit_mm)) ? opt->unit_mm : 30.0;
    c.warn = warn;
    c.err = err;

    json_error_t je;
    json_t *root = json_loadb(text, len, 0, &je);
    if (!root) {
        int line = 1, col = 1;
        json_error_where(text, len, &je, &line, &col);
        return mg_fail(err, MG_ERR_INPUT, filename, line, col, "invalid JSON: %s", je.text);
    }
    mg_status s = MG_OK;
    idrec *ids = NULL;
    jpart *parts = NULL;
    size_t nparts = 0;
    mg_joint *j = mg_joint_new();
    const char *mname = NULL;
    json_t *mod = json_is_object(root) ? ji_pick_module(&c, root, &mname) : NULL;
    if (!j)
        s = ji_oom(&c);
    else if (!json_is_object(root))
        s = mg_fail(err, MG_ERR_INPUT, filename, 0, 0, "not a MiGumi project: the top level is not an object");
    else if (!json_is_object(mod))
        s = mg_fail(err, MG_ERR_INPUT, filename, 0, 0,
                    "not a MiGumi project: no module in 'moduleList' (or 'graph.moduleList')");
    if (s == MG_OK)
        s = ji_load_module(&c, mod, &ids);
    if (s == MG_OK) {
        json_t *desc = json_object_get(root, "description"), *nm = json_object_get(root, "name");
        if (json_is_string(nm) && *json_string_value(nm))
            j->meta.name = mg_strdup(json_string_value(nm));
        if (json_is_string(desc) && *json_string_value(desc))
            j->meta.description = mg_strdup(json_string_value(desc));
        json_t *x = json_object_get(root, MG_JX_KEY);
        if (x) {
            free(j->meta.name);
            free(j->meta.description);
            j->meta.name = j->meta.description = NULL;
            apply_extras(&c, x, j);
        }
    }
    /* Parts, in nodes[] order; a later RegisterGeometry with the same name replaces the
     * earlier one in place. */
    size_t ngeo = 0;
    for (size_t i = 0; s == MG_OK && i < c.nnodes; i++)
        ngeo += ji_is(&c, i, "RegisterGeometry") && !c.nodes[i].has_out;
    if (s == MG_OK && ngeo == 0)
        s = mg_fail(err, MG_ERR_INPUT, filename, 0, 0, "no RegisterGeometry root in module '%s'", mname);
    if (s == MG_OK && !(parts = calloc(ngeo, sizeof *parts)))
        s = ji_oom(&c);
    for (size_t i = 0; s == MG_OK && i < c.nnodes; i++) {
        if (!ji_is(&c, i, "RegisterGeometry") || c.nodes[i].has_out)
            continue;
        const char *name;
        if ((s = ji_get_str(&c, i, "name", &name)) != MG_OK)
            break;
        mg_part P;
        if ((s = ji_build_part(&c, i, name, &P)) != MG_OK)
            break;
        size_t slot = nparts;
        for (size_t q = 0; q < nparts; q++)
            if (strcmp(parts[q].json_name, name) == 0)
                slot = q;
        if (slot < nparts) {
            mg_warn(warn, "node %s: part '%s' registered twice; the later one wins", c.nodes[i].id, name);
            ji_part_free(&parts[slot].part);
            free(parts[slot].json_name);
        } else {
            nparts++;
        }
        parts[slot].part = P;
        parts[slot].json_name = mg_strdup(name);
        if (!parts[slot].json_name)
            s = ji_oom(&c);
    }
    if (s == MG_OK) {
        j->parts = calloc(nparts, sizeof *j->parts);
        if (!j->parts)
            s = ji_oom(&c);
    }
    for (size_t q = 0; s == MG_OK && q < nparts; q++) {
        /* Model names must be identifiers (the .mxg writer needs them). */
        const char *jn = parts[q].json_name;
        char *nm = ji_ident_ok(jn) ? mg_strdup(jn) : ji_sanitize_name(jn);
        for (size_t tries = 2; nm && mg_joint_find_part(j, nm) >= 0; tries++) {
            char *base = ji_sanitize_name(jn);
            size_t cap = strlen(base ? base : "") + 24;
            free(nm);
            nm = base ? malloc(cap) : NULL;
            if (nm)
                snprintf(nm, cap, "%s_%zu", base, tries);
            free(base);
        }
        if (!nm) {
            s = ji_oom(&c);
            break;
        }
        if (strcmp(nm, jn) != 0)
            mg_warn(warn, "part '%s' renamed '%s' (part names must be identifiers)", jn, nm);
        j->parts[q] = parts[q].part;
        memset(&parts[q].part, 0, sizeof parts[q].part);
        j->parts[q].name = nm;
        j->parts[q].allow_end_grain = extra_allows_end_grain(&c, jn);
        j->nparts++;
    }
    if (s == MG_OK)
        s = build_states(&c, j, parts);
    if (s == MG_OK)
        s = check_ranges(&c, j);
    for (size_t q = 0; parts && q < nparts; q++) {
        ji_part_free(&parts[q].part);
        free(parts[q].json_name);
    }
    free(parts);
    for (size_t k = 0; k < c.nnodes; k++)
        free(c.nodes[k].in);
    free(c.nodes);
    free(c.conns);
    free(ids);
    json_decref(root);
    if (s != MG_OK) {
        mg_joint_free(j);
        return s;
    }
    *out = j;
    return MG_OK;
}

mg_status mg_json_import_file(const char *path, const mg_json_options *opt, mg_joint **out,
                              mg_warnings *warn, mg_error *err)
{
    char *text;
    size_t len;
    *out = NULL;
    mg_status s = mg_read_file(path, &text, &len, err);
    if (s != MG_OK)
        return s;
    s = mg_json_import(text, len, path, opt, out, warn, err);
    free(text);
    return s;
}
