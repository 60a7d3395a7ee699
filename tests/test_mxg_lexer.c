/* The .mxg lexer: token kinds, values, exact positions, and lexical errors. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "testutil.h"
#include "mxg/lexer.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef struct tk {
    mg_tok_kind kind;
    int line, col;
} tk;

/* Lex all of src (len bytes) and compare with the expected tokens (ending with EOF). */
static void expect_tokens(const char *src, size_t len, const tk *want, size_t n)
{
    mg_lexer lx;
    mx_lex_init(&lx, src, len, "t.mxg");
    for (size_t i = 0; i < n; i++) {
        mg_token t;
        mg_error err;
        mg_error_clear(&err);
        assert_int_equal(mx_lex_next(&lx, &t, &err), MG_OK);
        if (t.kind != want[i].kind || t.line != want[i].line || t.col != want[i].col)
            fail_msg("token %zu: kind %d at %d:%d, want kind %d at %d:%d", i, t.kind, t.line,
                     t.col, want[i].kind, want[i].line, want[i].col);
    }
}

static void test_punctuation_and_positions(void **state)
{
    (void)state;
    const char *src = "part a {\n  x = [1, 2]; (b) + - * / ^ }\n";
    tk want[] = {
        {MG_TK_IDENT, 1, 1},    {MG_TK_IDENT, 1, 6},    {MG_TK_LBRACE, 1, 8},
        {MG_TK_IDENT, 2, 3},    {MG_TK_ASSIGN, 2, 5},   {MG_TK_LBRACKET, 2, 7},
        {MG_TK_NUMBER, 2, 8},   {MG_TK_COMMA, 2, 9},    {MG_TK_NUMBER, 2, 11},
        {MG_TK_RBRACKET, 2, 12}, {MG_TK_SEMI, 2, 13},   {MG_TK_LPAREN, 2, 15},
        {MG_TK_IDENT, 2, 16},   {MG_TK_RPAREN, 2, 17},  {MG_TK_PLUS, 2, 19},
        {MG_TK_MINUS, 2, 21},   {MG_TK_STAR, 2, 23},    {MG_TK_SLASH, 2, 25},
        {MG_TK_CARET, 2, 27},   {MG_TK_RBRACE, 2, 29},  {MG_TK_EOF, 3, 1},
    };
    expect_tokens(src, strlen(src), want, sizeof want / sizeof want[0]);
}

static void test_comments_utf8_columns(void **state)
{
    (void)state;
    /* Columns count code points: the Japanese string is 5 characters, 15 bytes. */
    const char *src = "# コメント\n\"腰掛蟻継ぎ\" x\r\n\ty # end";
    tk want[] = {{MG_TK_STRING, 2, 1}, {MG_TK_IDENT, 2, 9}, {MG_TK_IDENT, 3, 2}, {MG_TK_EOF, 3, 9}};
    expect_tokens(src, strlen(src), want, 4);
}

static void test_bom_is_skipped(void **state)
{
    (void)state;
    const char *src = "\xEF\xBB\xBFunits";
    tk want[] = {{MG_TK_IDENT, 1, 1}, {MG_TK_EOF, 1, 6}};
    expect_tokens(src, strlen(src), want, 2);
}

static void test_numbers(void **state)
{
    (void)state;
    const char *src = "12 1.5 .5 1e-3 2E+2 7. 0.000 1e-400";
    double want[] = {12, 1.5, 0.5, 1e-3, 200, 7, 0, 0};
    mg_lexer lx;
    mx_lex_init(&lx, src, strlen(src), "t");
    for (size_t i = 0; i < sizeof want / sizeof want[0]; i++) {
        mg_token t;
        mg_error err;
        assert_int_equal(mx_lex_next(&lx, &t, &err), MG_OK);
        assert_int_equal(t.kind, MG_TK_NUMBER);
        assert_near(t.num, want[i], 0);
    }
}

static void test_identifiers(void **state)
{
    (void)state;
    const char *src = "_a1 B_2 x9";
    mg_lexer lx;
    mx_lex_init(&lx, src, strlen(src), "t");
    mg_token t;
    mg_error err;
    assert_int_equal(mx_lex_next(&lx, &t, &err), MG_OK);
    assert_int_equal(t.kind, MG_TK_IDENT);
    assert_int_equal(t.len, 3);
    assert_memory_equal(t.start, "_a1", 3);
    assert_int_equal(mx_lex_next(&lx, &t, &err), MG_OK);
    assert_int_equal(t.len, 3);
    assert_int_equal(mx_lex_next(&lx, &t, &err), MG_OK);
    assert_memory_equal(t.start, "x9", 2);
}

static void test_string_escapes(void **state)
{
    (void)state;
    const char *src = "\"a\\\"b\\\\c\\nd\\te\\u00e9\\u65e5 \xe6\x97\xa5\"";
    mg_lexer lx;
    mx_lex_init(&lx, src, strlen(src), "t");
    mg_token t;
    mg_error err;
    assert_int_equal(mx_lex_next(&lx, &t, &err), MG_OK);
    assert_int_equal(t.kind, MG_TK_STRING);
    char *v = NULL;
    assert_int_equal(mx_lex_string_value(&lx, &t, &v, &err), MG_OK);
    assert_string_equal(v, "a\"b\\c\nd\te\xc3\xa9\xe6\x97\xa5 \xe6\x97\xa5");
    free(v);
}

/* Lex until an error; check the message fragment and its position. */
static void expect_error(const char *src, size_t len, const char *frag, int line, int col)
{
    mg_lexer lx;
    mx_lex_init(&lx, src, len, "bad.mxg");
    mg_error err;
    mg_error_clear(&err);
    for (int guard = 0; guard < 10000; guard++) {
        mg_token t;
        mg_status s = mx_lex_next(&lx, &t, &err);
        if (s != MG_OK) {
            assert_int_equal(s, MG_ERR_INPUT);
            if (!strstr(err.msg, frag))
                fail_msg("message '%s' lacks '%s'", err.msg, frag);
            assert_string_equal(err.file, "bad.mxg");
            if (err.line != line || err.col != col)
                fail_msg("'%s' at %d:%d, want %d:%d", err.msg, err.line, err.col, line, col);
            return;
        }
        if (t.kind == MG_TK_EOF)
            fail_msg("no error for input expecting '%s'", frag);
    }
    fail_msg("lexer did not stop");
}

static void test_errors(void **state)
{
    (void)state;
    expect_error("a \"abc\n\"", 8, "unterminated string", 1, 3);
    expect_error("a\n  \"abc", 8, "unterminated string", 2, 3);
    expect_error("x\0y", 3, "NUL byte", 1, 2);
    expect_error("x \xff", 3, "invalid UTF-8 byte 0xff", 1, 3);
    expect_error("# ok \xc3\xa9\n# bad \xc3(\n", 17, "invalid UTF-8 byte 0xc3 in a comment", 2, 7);
    expect_error("\"\xed\xa0\x80\"", 5, "in a string", 1, 2);
    expect_error("\xe6\x97\xa5", 3, "unexpected character U+65E5", 1, 1);
    expect_error("a $", 3, "unexpected character '$'", 1, 3);
    expect_error("a\x01", 2, "control character 0x01", 1, 2);
    expect_error("1e400", 5, "number out of range", 1, 1);
    expect_error("  5mm", 5, "malformed number: 'mm'", 1, 3);
    expect_error("1.5.2", 5, "malformed number", 1, 1);
    expect_error("1e", 2, "exponent has no digits", 1, 1);
    expect_error("\"\\q\"", 4, "unknown escape '\\q'", 1, 2);
    expect_error("\"\\u12\"", 6, "malformed \\u escape", 1, 2);
    expect_error("\"\\u0000\"", 8, "\\u0000 is not allowed", 1, 2);
    expect_error("\"\\ud800\"", 8, "surrogate", 1, 2);
    expect_error(". 5", 3, "unexpected character '.'", 1, 1);
}

static void test_long_input_is_linear(void **state)
{
    (void)state;
    /* 4 MB of "1+" on one line: must lex quickly with exact columns. */
    size_t n = 4u << 20;
    char *s = malloc(n + 2);
    assert_non_null(s);
    for (size_t i = 0; i < n; i += 2) {
        s[i] = '1';
        s[i + 1] = '+';
    }
    s[n] = 'z';
    s[n + 1] = '\0';
    mg_lexer lx;
    mx_lex_init(&lx, s, n + 1, "t");
    mg_token t;
    mg_error err;
    size_t count = 0;
    do {
        assert_int_equal(mx_lex_next(&lx, &t, &err), MG_OK);
        count++;
        if (t.kind == MG_TK_IDENT) {
            assert_int_equal(t.line, 1);
            assert_int_equal(t.col, (int)n + 1);
        }
    } while (t.kind != MG_TK_EOF);
    assert_int_equal(count, n + 2);
    free(s);
}

static void test_describe(void **state)
{
    (void)state;
    mg_token t = {MG_TK_IDENT, "hello", 5, 1, 1, 0};
    char buf[80];
    mx_tok_describe(&t, buf, sizeof buf);
    assert_string_equal(buf, "'hello'");
    t.kind = MG_TK_EOF;
    mx_tok_describe(&t, buf, sizeof buf);
    assert_string_equal(buf, "end of file");
    t.kind = MG_TK_NUMBER;
    t.start = "12.5";
    t.len = 4;
    mx_tok_describe(&t, buf, sizeof buf);
    assert_string_equal(buf, "number 12.5");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_punctuation_and_positions),
        cmocka_unit_test(test_comments_utf8_columns),
        cmocka_unit_test(test_bom_is_skipped),
        cmocka_unit_test(test_numbers),
        cmocka_unit_test(test_identifiers),
        cmocka_unit_test(test_string_escapes),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_long_input_is_linear),
        cmocka_unit_test(test_describe),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
