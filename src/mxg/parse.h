/* MXG parser internals (private to src/mxg/): values, the parser state, the name table,
 * and the entry points shared by parser.c (statements), expr.c (expressions and the
 * numeric built-ins) and shapes.c (the shape built-ins). */
#ifndef MG_MXG_PARSE_H
#define MG_MXG_PARSE_H

#include "lexer.h"
#include "migumi/mxg.h"

#include <stdint.h>

#define MX_MAX_DEPTH 256            /* expression nesting limit */
#define MX_MAX_SHAPE_DEPTH 1000     /* depth of a profile's CSG tree */
#define MX_MAX_WORK 2000000u        /* vertices and list items created or copied, in all */
#define MX_MAX_PROFILE 100000u      /* leaf vertices of one profile in canonical form */

/* ---- values ---- */
typedef enum mx_kind { MX_NUM = 0, MX_VEC, MX_LIST, MX_SHAPE } mx_kind;

typedef struct mx_value {
    mx_kind k;
    int n;                  /* MX_VEC: 2 or 3 */
    double v[3];            /* MX_NUM: v[0]; MX_VEC: v[0..n) */
    struct mx_value *items; /* MX_LIST: owned */
    size_t nitems;
    mg_csg *shape;          /* MX_SHAPE: owned */
    int sdepth;             /* MX_SHAPE: depth of the tree (a leaf is 1) */
    int line, col;          /* where the expression starts */
} mx_value;

void mx_value_free(mx_value *v);
mg_status mx_value_copy(mx_value *dst, const mx_value *src);
/* "a number", "a 2-vector", "a list of 4 items", "a shape". */
void mx_value_type(const mx_value *v, char *buf, size_t cap);

/* ---- name -> index hash table (keys copied) ---- */
typedef struct mx_map_entry {
    char *key;
    size_t len;
    uint64_t hash;
    size_t val;
} mx_map_entry;

typedef struct mx_map {
    mx_map_entry *e;
    size_t cap, n;
} mx_map;

/* Returns true and *val if present. */
bool mx_map_get(const mx_map *m, const char *key, size_t len, size_t *val);
mg_status mx_map_put(mx_map *m, const char *key, size_t len, size_t val);
void mx_map_free(mx_map *m);

/* ---- symbols (param / let) ---- */
typedef struct mx_sym {
    char *name;
    mx_value val;
    bool is_param;
    int line, col; /* declaration (the name token) */
} mx_sym;

/* ---- the parser ---- */
typedef struct mx_parser {
    mg_lexer lx;
    mg_token cur, nxt;
    bool has_nxt;
    const char *file; /* current error file name (the .mxg file, or "--set NAME") */
    mg_error *err;    /* never NULL inside the parser */
    /* A lexical error becomes an MG_TK_ERROR token; it is reported when the parser
     * fails at or after its position, so errors always come out in text order. */
    bool has_lexerr;
    mg_error lexerr;
    int depth;
    size_t work; /* against MX_MAX_WORK: keeps lets that double a shape from exploding */
    mx_sym *syms;
    size_t nsyms, capsyms;
    mx_map symmap;
} mx_parser;

/* Error at (line, col) of the current input. Always MG_ERR_INPUT. */
mg_status mx_fail(mx_parser *p, int line, int col, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
mg_status mx_advance(mx_parser *p);
/* The token after cur (lexed on demand). */
mg_status mx_peek(mx_parser *p, const mg_token **out);
/* Fails with "expected WHAT, found ..." unless cur is of kind k; then advances. */
mg_status mx_expect(mx_parser *p, mg_tok_kind k, const char *what);
bool mx_is_ident(const mg_token *t, const char *word);
/* 'name' shortened for messages (names may be huge). */
void mx_quote(char *buf, size_t cap, const char *s, size_t len);
/* Closest candidate within a small edit distance, or NULL. */
const char *mx_suggest(const char *s, size_t len, const char *const *cands, size_t ncands);
/* Closest declared param/let name, or NULL. */
const char *mx_suggest_sym(const mx_parser *p, const char *s, size_t len);

/* Charge n units of work; fails past MX_MAX_WORK. */
mg_status mx_charge(mx_parser *p, size_t n, int line, int col);

/* Parse and evaluate one expression at cur. */
mg_status mx_expr(mx_parser *p, mx_value *out);

/* ---- calls ---- */
typedef struct mx_arg {
    const char *name; /* NULL for positional; points into the source */
    size_t nlen;
    int line, col;    /* argument start (the name for named ones) */
    mx_value v;
} mx_arg;

typedef struct mx_args {
    mx_arg *a;
    size_t n, cap;
    char fname[48]; /* the callee's name for messages */
    int line, col;  /* the callee's name token */
} mx_args;

/* Parse "( arg, ... )" at cur (cur must be '('). */
mg_status mx_parse_args(mx_parser *p, mx_args *args);
void mx_args_free(mx_args *args);
/* Bind arguments to the parameter names: slots[i] = the value given for names[i] or
 * NULL. Fails on unknown/duplicate names, too many positionals. `npos` = how many of
 * the names may be given positionally. */
mg_status mx_bind(mx_parser *p, mx_args *args, const char *const *names, size_t nnames,
                  size_t npos, mx_value **slots);
/* Typed argument access with messages like "rect() expects 'size' as a 2-vector, got a
 * number". */
mg_status mx_want_num(mx_parser *p, const mx_args *args, const char *what, const mx_value *v,
                      double *out);
mg_status mx_want_vec(mx_parser *p, const mx_args *args, const char *what, const mx_value *v,
                      int n, double *out);
mg_status mx_want_shape(mx_parser *p, const mx_args *args, const char *what, mx_value *v,
                        mg_csg **out); /* takes the shape out of v */

/* Shape built-ins (shapes.c): whether `name` is one, and calling one (args parsed). */
bool mx_is_shape_fn(const char *name, size_t len);
mg_status mx_call_shape(mx_parser *p, mx_args *args, mx_value *out);
extern const char *const mx_shape_fn_names[];
/* Every vertex and amount of the tree is finite. */
/* Normalise *c (mg_csg_normalize), first refusing a tree whose normal form would exceed
 * the work limit; *c is NULL after a failure. */
mg_status mx_normalize(mx_parser *p, mg_csg **c, int line, int col);
/* Every coordinate and amount finite and within +-MG_MAX_LENGTH. */
bool mx_csg_finite(const mg_csg *c);
/* True for pi and every built-in function name (they cannot be redeclared). */
bool mx_is_builtin(const char *s, size_t len);
/* Degree trigonometry, exact at multiples of 30 and 45 degrees. */
double mx_sin_deg(double d);
double mx_cos_deg(double d);
extern const size_t mx_shape_fn_count;

#endif
