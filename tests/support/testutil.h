/* Helpers shared by the cmocka tests. Include after <cmocka.h>'s prerequisites:
 *   #include <stdarg.h> <stddef.h> <stdint.h> <setjmp.h> <cmocka.h> then "testutil.h" */
#ifndef MG_TESTUTIL_H
#define MG_TESTUTIL_H

#include <stddef.h>
#include <stdint.h>

/* cmocka's assert_float_equal works in float; this one is for doubles. */
#define assert_near(a, b, tol) mg_assert_near_impl((double)(a), (double)(b), (double)(tol), #a, #b, __FILE__, __LINE__)
void mg_assert_near_impl(double a, double b, double tol, const char *as, const char *bs,
                         const char *file, int line);

/* A library call must return MG_OK; otherwise fail printing the status and the error
 * message (err may be NULL): "call failed: input error: FILE:LINE:COL: error: ...". */
#define assert_ok(call, err) mg_assert_ok_impl((int)(call), (err), #call, __FILE__, __LINE__)
struct mg_error;
void mg_assert_ok_impl(int status, const struct mg_error *err, const char *call, const char *file, int line);

/* Deterministic PRNG (splitmix64 / xorshift) for property tests. */
typedef struct mg_rng { uint64_t s; } mg_rng;
uint64_t mg_rng_next(mg_rng *r);
double mg_rng_uniform(mg_rng *r, double lo, double hi);

/* Paths: MG_SOURCE_DIR, MG_BINARY_DIR, MG_CLI_PATH are compile definitions. */
/* Join dir and name into a static-lifetime buffer owned by the caller (cap bytes). */
const char *mg_test_path(char *buf, size_t cap, const char *dir, const char *name);
/* Run a shell command, capture stdout+stderr into *out (malloc'd), return exit status. */
int mg_test_run(const char *cmd, char **out);

/* Load the .mxg file rel (a path from the source folder, e.g. "joints/ari-tsugi.mxg");
 * a file that does not load fails the test with the loader's message (file:line:col). */
struct mg_joint;
struct mg_joint *mg_test_load_joint(const char *rel);

/* Append the loops of a `migumi geom` JSON shape file (tests/data/geom/NAME) to *S;
 * a file that does not parse fails the test with its line and column. */
struct mg_shape;
void mg_test_load_geom_json(const char *name, struct mg_shape *S);

/* A similarity of the plane: p -> k R(c, s) p + (tx, ty), R the rotation with cosine c
 * and sine s. mg_test_add_loop_x appends the loop v[0 .. n) so transformed to *S (bulges
 * unchanged: a similarity keeps arcs and their sense). */
typedef struct mg_test_xform {
    double c, s, k, tx, ty;
} mg_test_xform;
struct mg_vertex;
void mg_test_add_loop_x(struct mg_shape *S, const struct mg_vertex *v, size_t n, const mg_test_xform *X);

/* The two shapes are equal bit for bit (loop counts, vertex counts, every vertex and
 * bulge); else fail naming `what` and the first difference. */
void mg_test_assert_same_shape(const struct mg_shape *a, const struct mg_shape *b, const char *what);

/* The two joints write the same .mxg program, byte for byte; else fail naming `what`
 * and the first differing byte. */
struct mg_joint;
void mg_test_assert_same_program(const struct mg_joint *a, const struct mg_joint *b, const char *what);

#endif
