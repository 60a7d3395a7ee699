/* MiGumi JSON import, stage 1: the node graph — loading a module, node types, sockets
 * (a connection beats data), values and variable nodes. */
#include "json_import.h"
#include "json_extras.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const known_types[] = {
    "RegisterGeometry", "RegisterState", "NamedGeometry", "SetMaterial", "MarkerNode",
    "LinkedHeightField3D", "ApplyHeight", "PlaneV23D", "Rectangle2D", "Box2D", "Circle2D",
    "Trapezoid2D", "PolyLine2D", "PolyArc2D", "NullExpression2D", "Union", "Intersection",
    "Difference", "Complement", "Translate2D", "EulerRotate2D", "Scale2D", "Dilate2D",
    "Translate3D", "EulerRotate3D", "Box3D", "Cuboid3D", "Float", "Vec2", "Vec3", "Vec4",
    "UniformFloat", "UniformVec2", "UniformVec3", "BinaryOperator", "SplitVec2D", "SplitVec3D",
    "SplitVec4D", "RegisterMaterial"};

bool ji_is_known(const char *t)
{
    for (size_t i = 0; i < sizeof known_types / sizeof known_types[0]; i++)
        if (strcmp(t, known_types[i]) == 0)
            return true;
    return false;
}

bool ji_is(const jctx *c, size_t i, const char *t)
{
    return strcmp(c->nodes[i].type, t) == 0;
}

/* "unknown node type 'X'" for unknown types, else "node type 'X' cannot be used as WHAT". */
mg_status ji_bad_type(jctx *c, size_t i, const char *what)
{
    if (!ji_is_known(c->nodes[i].type))
        return NFAIL(c, i, MG_ERR_INPUT, "unknown node type '%s'", c->nodes[i].type);
    return NFAIL(c, i, MG_ERR_UNSUPPORTED, "node type '%s' cannot be used as %s", c->nodes[i].type,
                 what);
}

mg_status ji_enter(jctx *c, size_t i)
{
    if (c->nodes[i].busy)
        return NFAIL(c, i, MG_ERR_INPUT, "cycle in the connections through this %s node",
                     c->nodes[i].type);
    if (c->depth >= JI_MAX_DEPTH)
        return NFAIL(c, i, MG_ERR_INPUT, "node graph nested more than %d deep", JI_MAX_DEPTH);
    c->nodes[i].busy = true;
    c->depth++;
    return MG_OK;
}

void ji_leave(jctx *c, size_t i)
{
    c->nodes[i].busy = false;
    c->depth--;
}

/* ---- sockets ---- */

static bool sock_is(const char *s, const char *name, const char *alias)
{
    return strcmp(s, name) == 0 || (alias && strcmp(s, alias) == 0);
}

/* First connection into socket `name` (or its legacy alias); returns its index or -1. */
long ji_find_conn(const jctx *c, size_t i, const char *name, const char *alias)
{
    const jnode *n = &c->nodes[i];
    for (size_t k = 0; k < n->nin; k++)
        if (sock_is(c->conns[n->in[k]].input, name, alias))
            return (long)n->in[k];
    return -1;
}

json_t *ji_find_data(const jctx *c, size_t i, const char *name, const char *alias)
{
    json_t *d = json_object_get(c->nodes[i].data, name);
    if (!d && alias)
        d = json_object_get(c->nodes[i].data, alias);
    return d;
}

/* Unwrap asmblr's tagged encoding {"type": ..., "data": ...}. */
json_t *ji_untag(json_t *j)
{
    for (int k = 0; k < 4 && json_is_object(j); k++) {
        json_t *d = json_object_get(j, "data");
        if (!d || !json_is_string(json_object_get(j, "type")))
            break;
        j = d;
    }
    return j;
}

/* A number, a 1-element array (scalar) or an array of 2..4 numbers. */
bool ji_parse_jval(json_t *j, jval *out)
{
    j = ji_untag(j);
    if (json_is_number(j)) {
        out->n = 1;
        out->v[0] = json_number_value(j);
        return true;
    }
    if (!json_is_array(j))
        return false;
    size_t n = json_array_size(j);
    if (n < 1 || n > 4)
        return false;
    for (size_t k = 0; k < n; k++) {
        json_t *e = ji_untag(json_array_get(j, k));
        if (json_is_array(e) && json_array_size(e) == 1)
            e = ji_untag(json_array_get(e, 0));
        if (!json_is_number(e))
            return false;
        out->v[k] = json_number_value(e);
    }
    out->n = (int)n;
    return true;
}

mg_status ji_eval_value(jctx *c, size_t i, const char *out_sock, jval *out);

/* want: 1 = number, 2..4 = vector of that size, 0 = either. */
mg_status ji_get_num(jctx *c, size_t i, const char *sock, const char *alias, int want, jval *out)
{
    long k = ji_find_conn(c, i, sock, alias);
    mg_status s;
    if (k >= 0) {
        s = ji_eval_value(c, c->conns[k].src, c->conns[k].out, out);
        if (s != MG_OK)
            return s;
    } else {
        json_t *d = ji_find_data(c, i, sock, alias);
        if (!d)
            return NFAIL(c, i, MG_ERR_INPUT, "%s: missing parameter '%s'", c->nodes[i].type, sock);
        if (!ji_parse_jval(d, out))
            return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' is not a number or a vector",
                         c->nodes[i].type, sock);
    }
    for (int m = 0; m < out->n; m++)
        if (!isfinite(out->v[m]))
            return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' is not finite", c->nodes[i].type, sock);
    if (want == 1 && out->n != 1)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' must be a number, got %d values",
                     c->nodes[i].type, sock, out->n);
    if (want > 1 && out->n != want)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' must be a %d-vector, got %d value%s",
                     c->nodes[i].type, sock, want, out->n, out->n == 1 ? "" : "s");
    return MG_OK;
}

mg_status ji_get_scalar(jctx *c, size_t i, const char *sock, const char *alias, double *v)
{
    jval j;
    mg_status s = ji_get_num(c, i, sock, alias, 1, &j);
    if (s == MG_OK)
        *v = j.v[0];
    return s;
}

mg_status ji_get_str(jctx *c, size_t i, const char *sock, const char **out)
{
    if (ji_find_conn(c, i, sock, NULL) >= 0)
        return NFAIL(c, i, MG_ERR_UNSUPPORTED, "%s: parameter '%s' must be a literal string, not a "
                     "connection", c->nodes[i].type, sock);
    json_t *d = ji_untag(ji_find_data(c, i, sock, NULL));
    if (json_is_array(d) && json_array_size(d) == 1)
        d = ji_untag(json_array_get(d, 0));
    if (!d)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: missing parameter '%s'", c->nodes[i].type, sock);
    if (!json_is_string(d))
        return NFAIL(c, i, MG_ERR_INPUT, "%s: parameter '%s' must be a string", c->nodes[i].type, sock);
    *out = json_string_value(d);
    return MG_OK;
}

/* The node feeding socket `name` (required). */
mg_status ji_get_input(jctx *c, size_t i, const char *name, const char *alias, size_t *src)
{
    long k = ji_find_conn(c, i, name, alias);
    if (k < 0)
        return NFAIL(c, i, MG_ERR_INPUT, "%s: missing input '%s'", c->nodes[i].type, name);
    *src = c->conns[k].src;
    return MG_OK;
}

/* ---- variable nodes ---- */

static mg_status binop(jctx *c, size_t i, jval *out)
{
    const char *op = NULL;
    json_t *o = ji_untag(ji_find_data(c, i, "op", "operator"));
    if (json_is_string(o))
        op = json_string_value(o);
    if (!op)
        return NFAIL(c, i, MG_ERR_INPUT, "BinaryOperator: missing parameter 'op'");
    int kind;
    if (!strcmp(op, "ADD") || !strcmp(op, "add") || !strcmp(op, "+"))
        kind = 0;
    else if (!strcmp(op, "SUB") || !strcmp(op, "sub") || !strcmp(op, "-"))
        kind = 1;
    else if (!strcmp(op, "MUL") || !strcmp(op, "mul") || !strcmp(op, "*"))
        kind = 2;
    else if (!strcmp(op, "DIV") || !strcmp(op, "div") || !strcmp(op, "/"))
        kind = 3;
    else
        return NFAIL(c, i, MG_ERR_UNSUPPORTED, "BinaryOperator: unsupported operator '%s' (ADD, SUB, "
                     "MUL, DIV)", op);
    jval a, b;
    mg_status s = ji_get_num(c, i, "expr_0", "expr1", 0, &a);
    if (s == MG_OK)
        s = ji_get_num(c, i, "expr_1", "expr2", 0, &b);
    if (s != MG_OK)
        return s;
    if (a.n != b.n && a.n != 1 && b.n != 1)
        return NFAIL(c, i, MG_ERR_INPUT, "BinaryOperator: operands of sizes %d and %d", a.n, b.n);
    out->n = a.n > b.n ? a.n : b.n;
    for (int k = 0; k < out->n; k++) {
        double x = a.v[a.n == 1 ? 0 : k], y = b.v[b.n == 1 ? 0 : k], r;
        switch (kind) {
        case 0: r = x + y; break;
        case 1: r = x - y; break;
        case 2: r = x * y; break;
        default:
            if (y == 0.0)
                return NFAIL(c, i, MG_ERR_INPUT, "BinaryOperator: division by zero");
            r = x / y;
        }
        if (!isfinite(r))
            return NFAIL(c, i, MG_ERR_INPUT, "BinaryOperator: result is not finite");
        out->v[k] = r;
    }
    return MG_OK;
}

static mg_status eval_value_inner(jctx *c, size_t i, const char *out_sock, jval *out)
{
    static const char *const comp[4] = {"x", "y", "z", "w"};
    static const char *const legacy[4] = {"value_1", "value_2", "value_3", "value_4"};
    const char *t = c->nodes[i].type;
    if (!strcmp(t, "Float") || !strcmp(t, "UniformFloat"))
        return ji_get_num(c, i, "value", NULL, 1, out);
    if (!strcmp(t, "UniformVec2"))
        return ji_get_num(c, i, "value", NULL, 2, out);
    if (!strcmp(t, "UniformVec3"))
        return ji_get_num(c, i, "value", NULL, 3, out);
    if (!strcmp(t, "Vec2") || !strcmp(t, "Vec3") || !strcmp(t, "Vec4")) {
        int n = t[3] - '0';
        out->n = n;
        for (int k = 0; k < n; k++) {
            mg_status s = ji_get_scalar(c, i, comp[k], legacy[k], &out->v[k]);
            if (s != MG_OK)
                return s;
        }
        return MG_OK;
    }
    if (!strcmp(t, "BinaryOperator"))
        return binop(c, i, out);
    if (!strncmp(t, "SplitVec", 8)) {
        int n = t[8] - '0';
        jval v;
        mg_status s = ji_get_num(c, i, "expr", NULL, n, &v);
        if (s != MG_OK)
            return s;
        for (int k = 0; k < n; k++)
            if (out_sock && (!strcmp(out_sock, legacy[k]) || !strcmp(out_sock, comp[k]))) {
                out->n = 1;
                out->v[0] = v.v[k];
                return MG_OK;
            }
        return NFAIL(c, i, MG_ERR_INPUT, "%s: no output '%s'", t, out_sock ? out_sock : "");
    }
    return ji_bad_type(c, i, "a parameter value");
}

mg_status ji_eval_value(jctx *c, size_t i, const char *out_sock, jval *out)
{
    mg_status s = ji_enter(c, i);
    if (s != MG_OK)
        return s;
    s = eval_value_inner(c, i, out_sock, out);
    ji_leave(c, i);
    return s;
}

/* ---- loading the graph ---- */


static int idrec_cmp(const void *a, const void *b)
{
    return strcmp(((const idrec *)a)->id, ((const idrec *)b)->id);
}

static long lookup_id(const idrec *ids, size_t n, const char *id)
{
    idrec key = {id, 0};
    const idrec *r = bsearch(&key, ids, n, sizeof *ids, idrec_cmp);
    return r ? (long)r->idx : -1;
}

static const char *renamed_type(const char *t)
{
    return strcmp(t, "Plane3D") == 0 ? "PlaneV23D" : t;
}

mg_status ji_load_module(jctx *c, json_t *mod, idrec **ids_out)
{
    const char *f = c->file;
    json_t *nodes = json_object_get(mod, "nodes"), *conns = json_object_get(mod, "connections");
    if (!json_is_array(nodes))
        return mg_fail(c->err, MG_ERR_INPUT, f, 0, 0, "module has no 'nodes' array");
    if (conns && !json_is_array(conns))
        return mg_fail(c->err, MG_ERR_INPUT, f, 0, 0, "module 'connections' is not an array");
    size_t nn = json_array_size(nodes), nc = json_array_size(conns);
    c->nodes = calloc(nn ? nn : 1, sizeof *c->nodes);
    c->conns = calloc(nc ? nc : 1, sizeof *c->conns);
    idrec *ids = calloc(nn ? nn : 1, sizeof *ids);
    *ids_out = ids;
    if (!c->nodes || !c->conns || !ids)
        return ji_oom(c);
    for (size_t k = 0; k < nn; k++) {
        json_t *n = json_array_get(nodes, k);
        json_t *id = json_object_get(n, "id"), *name = json_object_get(n, "name"),
               *data = json_object_get(n, "data");
        if (!json_is_object(n) || !json_is_string(id))
            return mg_fail(c->err, MG_ERR_INPUT, f, 0, 0, "node %zu has no string 'id'", k);
        if (!json_is_string(name))
            return mg_fail_node(c->err, MG_ERR_INPUT, f, json_string_value(id), "node has no type ('name')");
        if (data && !json_is_object(data))
            return mg_fail_node(c->err, MG_ERR_INPUT, f, json_string_value(id), "node 'data' is not an object");
        c->nodes[k].id = json_string_value(id);
        c->nodes[k].type = renamed_type(json_string_value(name));
        c->nodes[k].data = data;
        ids[k] = (idrec){c->nodes[k].id, k};
    }
    c->nnodes = nn;
    qsort(ids, nn, sizeof *ids, idrec_cmp);
    for (size_t k = 1; k < nn; k++)
        if (strcmp(ids[k - 1].id, ids[k].id) == 0)
            return mg_fail_node(c->err, MG_ERR_INPUT, f, ids[k].id, "duplicate node id");
    for (size_t k = 0; k < nc; k++) {
        json_t *e = json_array_get(conns, k);
        json_t *src = json_object_get(e, "source"), *dst = json_object_get(e, "target"),
               *so = json_object_get(e, "sourceOutput"), *ti = json_object_get(e, "targetInput");
        if (!json_is_string(src) || !json_is_string(dst) || !json_is_string(ti) || (so && !json_is_string(so)))
            return mg_fail(c->err, MG_ERR_INPUT, f, 0, 0,
                           "connection %zu needs string 'source', 'target' and 'targetInput'", k);
        long a = lookup_id(ids, nn, json_string_value(src)), b = lookup_id(ids, nn, json_string_value(dst));
        if (a < 0 || b < 0)
            return mg_fail_node(c->err, MG_ERR_INPUT, f, json_string_value(a < 0 ? src : dst),
                                "connection %zu refers to a node that does not exist", k);
        c->conns[k] = (jconn){(size_t)a, (size_t)b, so ? json_string_value(so) : "expr", json_string_value(ti)};
        c->nodes[a].has_out = true;
        c->nodes[b].nin++;
    }
    c->nconns = nc;
    for (size_t k = 0; k < nn; k++) {
        c->nodes[k].in = calloc(c->nodes[k].nin ? c->nodes[k].nin : 1, sizeof(size_t));
        if (!c->nodes[k].in)
            return ji_oom(c);
        c->nodes[k].nin = 0;
    }
    for (size_t k = 0; k < nc; k++) {
        jnode *d = &c->nodes[c->conns[k].dst];
        d->in[d->nin++] = k;
    }
    return MG_OK;
}

json_t *ji_pick_module(jctx *c, json_t *root, const char **mname)
{
    json_t *ml = json_object_get(root, "moduleList");
    if (!ml)
        ml = json_object_get(json_object_get(root, "graph"), "moduleList");
    if (json_is_array(ml)) {
        size_t n = json_array_size(ml);
        if (n == 0)
            return NULL;
        size_t pick = 0;
        if (n > 1)
            for (size_t k = 0; k < n; k++) {
                json_t *nm = json_object_get(json_array_get(ml, k), "name");
                if (json_is_string(nm) && strcmp(json_string_value(nm), "migumi") == 0) {
                    pick = k;
                    break;
                }
            }
        json_t *nm = json_object_get(json_array_get(ml, pick), "name");
        *mname = json_is_string(nm) ? json_string_value(nm) : "module_0";
        if (n > 1)
            mg_warn(c->warn, "%zu modules; using '%s'", n, *mname);
        return json_array_get(ml, pick);
    }
    if (!json_is_object(ml) || json_object_size(ml) == 0)
        return NULL;
    json_t *m = json_object_get(ml, "migumi");
    if (m && json_object_size(ml) > 1) {
        *mname = "migumi";
    } else {
        /* The first key in file order (jansson keeps insertion order when iterating). */
        void *it = json_object_iter(ml);
        *mname = json_object_iter_key(it);
        m = json_object_iter_value(it);
    }
    if (json_object_size(ml) > 1)
        mg_warn(c->warn, "%zu modules; using '%s'", json_object_size(ml), *mname);
    return m;
}
