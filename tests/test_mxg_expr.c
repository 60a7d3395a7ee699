/* .mxg expressions: precedence, vectors, the numeric built-ins (degrees), errors with
 * positions, params referencing earlier params, and CLI overrides. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "mxg/parse.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Evaluate one expression with no declared names. */
static mg_status eval(const char *src, mx_value *out, mg_error *err)
{
    mx_parser p;
    memset(&p, 0, sizeof p);
    mg_error_clear(err);
    p.file = "e";
    p.err = err;
    mx_lex_init(&p.lx, src, strlen(src), "e");
    memset(out, 0, sizeof *out);
    mg_status s = mx_advance(&p);
    if (s == MG_OK)
        s = mx_expr(&p, out);
    if (s == MG_OK && p.cur.kind != MG_TK_EOF) {
        mx_value_free(out);
        s = mx_fail(&p, p.cur.line, p.cur.col, "trailing input");
    }
    return s;
}

static double num(const char *src)
{
    mx_value v;
    mg_error err;
    mg_status s = eval(src, &v, &err);
    if (s != MG_OK)
        fail_msg("'%s' failed: %s", src, err.msg);
    if (v.k != MX_NUM)
        fail_msg("'%s' is not a number", src);
    return v.v[0];
}

static void vec(const char *src, int n, double a, double b, double c)
{
    mx_value v;
    mg_error err;
    mg_status s = eval(src, &v, &err);
    if (s != MG_OK)
        fail_msg("'%s' failed: %s", src, err.msg);
    assert_int_equal(v.k, MX_VEC);
    assert_int_equal(v.n, n);
    assert_near(v.v[0], a, 1e-12);
    assert_near(v.v[1], b, 1e-12);
    if (n == 3)
        assert_near(v.v[2], c, 1e-12);
}

static void bad(const char *src, const char *frag, int line, int col)
{
    mx_value v;
    mg_error err;
    mg_status s = eval(src, &v, &err);
    if (s == MG_OK) {
        mx_value_free(&v);
        fail_msg("'%s' did not fail (want '%s')", src, frag);
    }
    assert_int_equal(s, MG_ERR_INPUT);
    if (!strstr(err.msg, frag))
        fail_msg("'%s': message '%s' lacks '%s'", src, err.msg, frag);
    if (err.line != line || err.col != col)
        fail_msg("'%s': '%s' at %d:%d, want %d:%d", src, err.msg, err.line, err.col, line, col);
}

static void test_precedence(void **state)
{
    (void)state;
    assert_near(num("1 + 2 * 3"), 7, 0);
    assert_near(num("(1 + 2) * 3"), 9, 0);
    assert_near(num("10 - 4 - 3"), 3, 0);
    assert_near(num("24 / 4 / 2"), 3, 0);
    assert_near(num("-2 ^ 2"), -4, 0);
    assert_near(num("2 ^ 3 ^ 2"), 512, 0);
    assert_near(num("2 ^ -1"), 0.5, 0);
    assert_near(num("-(3)"), -3, 0);
    assert_near(num("+3 - -2"), 5, 0);
    assert_near(num("2 * -3"), -6, 0);
    assert_near(num("(-2) ^ 2"), 4, 0);
    assert_near(num("(-8) ^ 3"), -512, 0);
    assert_near(num("1 - 2 * 3 ^ 2 / 6"), -2, 0);
    assert_near(num("pi"), MG_PI, 0);
    assert_near(num(".5e1"), 5, 0);
}

static void test_vectors(void **state)
{
    (void)state;
    vec("[1, 2]", 2, 1, 2, 0);
    vec("[1, 2, 3,]", 3, 1, 2, 3);
    vec("[1, 2] + [3, 4]", 2, 4, 6, 0);
    vec("[1, 2, 3] - [1, 1, 1]", 3, 0, 1, 2);
    vec("2 * [1, 2]", 2, 2, 4, 0);
    vec("[1, 2] * 3", 2, 3, 6, 0);
    vec("[3, 6] / 3", 2, 1, 2, 0);
    vec("-[1, -2]", 2, -1, 2, 0);
    vec("[1 + 1, 2 * 2, sqrt(9)]", 3, 2, 4, 3);
    assert_near(num("len([3, 4])"), 5, 0);
    assert_near(num("len([1e300, 1e300])"), 1e300 * sqrt(2.0), 1e285);
    assert_near(num("x([1, 2, 3]) + y([1, 2, 3]) * 10 + z([1, 2, 3]) * 100"), 321, 0);
    mx_value v;
    mg_error err;
    assert_int_equal(eval("[[0, 0], [1, 0], [1, 1]]", &v, &err), MG_OK);
    assert_int_equal(v.k, MX_LIST);
    assert_int_equal(v.nitems, 3);
    assert_int_equal(v.items[2].k, MX_VEC);
    assert_int_equal(v.items[2].line, 1);
    assert_int_equal(v.items[2].col, 18);
    mx_value_free(&v);
}

static void test_trig_in_degrees(void **state)
{
    (void)state;
    assert_near(num("sin(30)"), 0.5, 0);
    assert_near(num("sin(90)"), 1, 0);
    assert_near(num("sin(180)"), 0, 0);
    assert_near(num("sin(-90)"), -1, 0);
    assert_near(num("cos(90)"), 0, 0);
    assert_near(num("cos(60)"), 0.5, 0);
    assert_near(num("cos(720)"), 1, 0);
    assert_near(num("tan(45)"), 1, 0);
    assert_near(num("tan(-45)"), -1, 0);
    assert_near(num("sin(10)"), sin(10 * MG_PI / 180), 1e-15);
    assert_near(num("asin(0.5)"), 30, 0);
    assert_near(num("acos(0.5)"), 60, 0);
    assert_near(num("acos(-1)"), 180, 0);
    assert_near(num("atan(1)"), 45, 0);
    assert_near(num("atan2(1, 1)"), 45, 0);
    assert_near(num("atan2(1, -1)"), 135, 0);
    assert_near(num("atan2(-1, 0)"), -90, 0);
    assert_near(num("rad(180)"), MG_PI, 1e-15);
    assert_near(num("deg(pi)"), 180, 1e-12);
    assert_near(num("sin(deg(pi / 6))"), 0.5, 1e-15);
}

static void test_other_functions(void **state)
{
    (void)state;
    assert_near(num("sqrt(16)"), 4, 0);
    assert_near(num("abs(-3)"), 3, 0);
    assert_near(num("min(3, 1, 2)"), 1, 0);
    assert_near(num("max(3, 1, 2)"), 3, 0);
    assert_near(num("min(7)"), 7, 0);
    assert_near(num("floor(-1.5)"), -2, 0);
    assert_near(num("ceil(1.2)"), 2, 0);
    assert_near(num("round(2.5)"), 3, 0);
    assert_near(num("round(-2.5)"), -3, 0);
}

static void test_errors(void **state)
{
    (void)state;
    bad("sine(30)", "unknown function 'sine' (did you mean 'sin'?)", 1, 1);
    bad("1 + foo", "unknown name 'foo'", 1, 5);
    bad("p1", "unknown name 'p1' (did you mean 'pi'?)", 1, 1);
    bad("1 / 0", "division by zero", 1, 3);
    bad("[1, 2] / (1 - 1)", "division by zero", 1, 8);
    bad("sqrt(-1)", "sqrt(-1): the argument is negative", 1, 1);
    bad("2 * sqrt(0 - 4)", "sqrt(-4)", 1, 5);
    bad("asin(2)", "asin(2) is undefined", 1, 1);
    bad("acos(-1.5)", "acos(-1.5) is undefined", 1, 1);
    bad("tan(90)", "tan(90) is undefined", 1, 1);
    bad("tan(-270)", "is undefined", 1, 1);
    bad("atan2(0, 0)", "atan2(0, 0) is undefined", 1, 1);
    bad("0 ^ -1", "division by zero", 1, 3);
    bad("(-2) ^ 0.5", "is not a real number", 1, 6);
    bad("1e308 * 10", "'*' overflows", 1, 7);
    bad("10 ^ 400", "'^' overflows", 1, 4);
    bad("1e308 + 1e308", "'+' overflows", 1, 7);
    bad("sin(1, 2)", "sin() expects 1 argument, got 2", 1, 8);
    bad("atan2(1)", "atan2() expects 2 arguments, got 1", 1, 1);
    bad("min()", "min() expects at least 1 argument, got 0", 1, 1);
    bad("sin([1, 2])", "sin() expects a number, got a 2-vector", 1, 5);
    bad("max(1, [1, 2])", "max() expects numbers, argument 2 is a 2-vector", 1, 8);
    bad("sin(x = 1)", "sin() takes no named arguments", 1, 5);
    bad("len(3)", "len() expects a vector, got a number", 1, 5);
    bad("z([1, 2])", "z() of a 2-vector", 1, 3);
    bad("[1, 2] + [1, 2, 3]", "'+' needs vectors of the same size", 1, 8);
    bad("[1, 2] * [1, 2]", "operator '*' cannot combine a 2-vector and a 2-vector", 1, 8);
    bad("3 / [1, 2]", "operator '/' cannot combine a number and a 2-vector", 1, 3);
    bad("1 - [1, 2]", "operator '-' cannot combine a number and a 2-vector", 1, 3);
    bad("[1, 2] ^ 2", "operator '^' cannot combine", 1, 8);
    bad("-rect([1, 1])", "unary '-' cannot negate a shape", 1, 1);
    bad("[1, 2, 3, 4]", "a vector has 2 or 3 components", 1, 11);
    bad("[1]", "got 1", 1, 1);
    bad("[]", "empty list", 1, 1);
    bad("[1, [1, 2]]", "list mixes numbers and a 2-vector", 1, 5);
    bad("[[1, 2], 3]", "list mixes vectors and a number", 1, 10);
    bad("[[[1, 2], [3, 4]]]", "a list holds numbers (a vector) or vectors (points)", 1, 2);
    bad("(1 + 2", "expected ')' to close the '(' at 1:1, found end of file", 1, 7);
    bad("[1, 2", "expected ',' or ']' in a list, found end of file", 1, 6);
    bad("1 +", "expected an expression, found end of file", 1, 4);
    bad("* 2", "expected an expression, found '*'", 1, 1);
    bad("\"s\"", "a string is not a value", 1, 1);
    bad("sqrt", "'sqrt' is a function; call it as sqrt(...)", 1, 1);
    bad("box(1)", "box() describes a stock", 1, 1);
    bad("1e999", "number out of range", 1, 1);
}

static void test_nesting_limit(void **state)
{
    (void)state;
    char buf[2048];
    /* 200 levels are fine, 300 are not. */
    size_t k = 0;
    for (int i = 0; i < 200; i++)
        buf[k++] = '(';
    buf[k++] = '1';
    for (int i = 0; i < 200; i++)
        buf[k++] = ')';
    buf[k] = '\0';
    assert_near(num(buf), 1, 0);
    k = 0;
    for (int i = 0; i < 300; i++)
        buf[k++] = '[';
    buf[k] = '\0';
    bad(buf, "nesting too deep", 1, MX_MAX_DEPTH + 1);
    k = 0;
    for (int i = 0; i < 300; i++)
        buf[k++] = '-';
    buf[k++] = '1';
    buf[k] = '\0';
    bad(buf, "nesting too deep", 1, MX_MAX_DEPTH + 1);
}

static void test_long_sum(void **state)
{
    (void)state;
    /* A 1 MB sum: iterative, no recursion, no quadratic cost. */
    size_t n = 1u << 20;
    char *s = malloc(n + 2);
    assert_non_null(s);
    s[0] = '0';
    for (size_t i = 1; i + 1 < n; i += 2) {
        s[i] = '+';
        s[i + 1] = '1';
    }
    s[n - 1] = '\0';
    assert_near(num(s), (double)((n - 2) / 2), 0);
    free(s);
}

/* ---- params, lets and overrides through the full parser ---- */

static const char *PART = "\npart p { stock box(min = [0, 0, 0], max = [1, 1, 1]) }\n";

static mg_joint *parse_with(const char *head, const mg_override *ov, size_t nov, mg_error *err)
{
    size_t n = strlen(head) + strlen(PART) + 1;
    char *src = malloc(n);
    assert_non_null(src);
    snprintf(src, n, "%s%s", head, PART);
    mg_joint *j = NULL;
    mg_error_clear(err);
    mg_mxg_parse(src, strlen(src), "t.mxg", ov, nov, &j, err);
    free(src);
    return j;
}

static double param(const mg_joint *j, const char *name)
{
    for (size_t i = 0; i < j->nparams; i++)
        if (strcmp(j->params[i].name, name) == 0)
            return j->params[i].value;
    fail_msg("no param %s", name);
    return NAN;
}

static void test_params_and_lets(void **state)
{
    (void)state;
    mg_error err;
    mg_joint *j = parse_with("param a = 2\nlet b = a * 3\nparam c = b + a ^ 2\nparam v = [a, b]\n"
                             "let s = rect([a, b])\nparam w = x(v) + len([3, 4])",
                             NULL, 0, &err);
    if (!j)
        fail_msg("%s", err.msg);
    assert_int_equal(j->nparams, 4);
    assert_string_equal(j->params[0].name, "a");
    assert_near(param(j, "c"), 10, 0);
    assert_true(isnan(param(j, "v"))); /* vector params are listed with value NAN */
    assert_near(param(j, "w"), 7, 0);
    assert_false(j->params[0].overridden);
    mg_joint_free(j);
}

static void test_overrides(void **state)
{
    (void)state;
    mg_error err;
    const char *head = "param a = 2\nparam b = a * 10\nparam v = [1, 2]\n";
    mg_override ov[] = {{"a", "5"}, {"v", "[a, a + 1]"}};
    mg_joint *j = parse_with(head, ov, 2, &err);
    if (!j)
        fail_msg("%s", err.msg);
    assert_near(param(j, "a"), 5, 0);
    assert_near(param(j, "b"), 50, 0); /* later params see the override */
    assert_true(j->params[0].overridden);
    assert_false(j->params[1].overridden);
    assert_true(j->params[2].overridden);
    mg_joint_free(j);

    /* An override may use earlier params and the file's own value. */
    mg_override ov2[] = {{"b", "b + a"}};
    j = parse_with(head, ov2, 1, &err);
    assert_non_null(j);
    assert_near(param(j, "b"), 22, 0);
    mg_joint_free(j);

    mg_override ov3[] = {{"x", "1"}};
    assert_null(parse_with(head, ov3, 1, &err));
    assert_int_equal(err.code, MG_ERR_INPUT);
    assert_string_equal(err.file, "--set");
    assert_string_equal(err.msg, "no param named 'x'");
    char line[2048];
    mg_error_format(&err, line, sizeof line);
    assert_string_equal(line, "--set: error: no param named 'x'");

    mg_override ov4[] = {{"bb", "1"}};
    assert_null(parse_with(head, ov4, 1, &err));
    assert_string_equal(err.msg, "no param named 'bb' (did you mean 'b'?)");

    mg_override ov5[] = {{"a", "1 +* 2"}};
    assert_null(parse_with(head, ov5, 1, &err));
    assert_string_equal(err.file, "--set a");
    assert_int_equal(err.line, 1);
    assert_int_equal(err.col, 4);
    assert_non_null(strstr(err.msg, "expected an expression, found '*'"));

    mg_override ov6[] = {{"a", "[1, 2]"}};
    assert_null(parse_with(head, ov6, 1, &err));
    assert_non_null(strstr(err.msg, "param 'a' is a number in the file, the override gives a 2-vector"));

    mg_override ov7[] = {{"a", "1"}, {"a", "2"}};
    assert_null(parse_with(head, ov7, 2, &err));
    assert_non_null(strstr(err.msg, "'a' is set twice"));

    mg_override ov8[] = {{"a", "1 2"}};
    assert_null(parse_with(head, ov8, 1, &err));
    assert_non_null(strstr(err.msg, "unexpected number 2 after the value"));

    mg_override ov9[] = {{"a", "1 / 0"}};
    assert_null(parse_with(head, ov9, 1, &err));
    assert_string_equal(err.msg, "division by zero");
    assert_int_equal(err.col, 3);

    mg_override ov10[] = {{"k", "1"}};
    assert_null(parse_with("let k = 1", ov10, 1, &err));
    assert_non_null(strstr(err.msg, "'k' is a let, not a param"));

    mg_override ov11[] = {{"a", ""}};
    assert_null(parse_with(head, ov11, 1, &err));
    assert_non_null(strstr(err.msg, "empty value"));
}

static void test_name_errors(void **state)
{
    (void)state;
    mg_error err;
    assert_null(parse_with("param width = 3\nlet y = widht", NULL, 0, &err));
    assert_string_equal(err.msg, "unknown name 'widht' (did you mean 'width'?)");
    assert_int_equal(err.line, 2);
    assert_int_equal(err.col, 9);
    assert_null(parse_with("param w = 3\n  let w = 4", NULL, 0, &err));
    assert_string_equal(err.msg, "duplicate name 'w' (first declared at 1:7)");
    assert_int_equal(err.line, 2);
    assert_int_equal(err.col, 7);
    assert_null(parse_with("let pi = 3", NULL, 0, &err));
    assert_null(parse_with("let q = q", NULL, 0, &err)); /* not yet declared */
    assert_string_equal(err.msg, "unknown name 'q'");
    /* x, y, z may be variable names; calls still reach the functions. */
    mg_joint *j = parse_with("let x = 2\nparam y = x * x([3, 4])", NULL, 0, &err);
    if (!j)
        fail_msg("%s", err.msg);
    assert_near(param(j, "y"), 6, 0);
    mg_joint_free(j);
    assert_null(parse_with("param w = 3\nlet q = w(1)", NULL, 0, &err));
    assert_string_equal(err.msg, "'w' is not a function");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_precedence),       cmocka_unit_test(test_vectors),
        cmocka_unit_test(test_trig_in_degrees),  cmocka_unit_test(test_other_functions),
        cmocka_unit_test(test_errors),           cmocka_unit_test(test_nesting_limit),
        cmocka_unit_test(test_long_sum),         cmocka_unit_test(test_params_and_lets),
        cmocka_unit_test(test_overrides),        cmocka_unit_test(test_name_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
