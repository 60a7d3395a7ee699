/* MXG lexer (private): turns .mxg text into tokens on demand, one at a time, so memory
 * stays constant whatever the input size. Positions are 1-based; columns count Unicode
 * code points (a tab is one column). The whole input must be valid UTF-8 (strings and
 * comments included); a NUL byte is an error. */
#ifndef MG_MXG_LEXER_H
#define MG_MXG_LEXER_H

#include "migumi/common.h"

typedef enum mg_tok_kind {
    MG_TK_EOF = 0,
    MG_TK_IDENT,
    MG_TK_NUMBER,
    MG_TK_STRING,
    MG_TK_LBRACE,   /* { */
    MG_TK_RBRACE,   /* } */
    MG_TK_LPAREN,   /* ( */
    MG_TK_RPAREN,   /* ) */
    MG_TK_LBRACKET, /* [ */
    MG_TK_RBRACKET, /* ] */
    MG_TK_COMMA,    /* , */
    MG_TK_ASSIGN,   /* = */
    MG_TK_PLUS,     /* + */
    MG_TK_MINUS,    /* - */
    MG_TK_STAR,     /* * */
    MG_TK_SLASH,    /* / */
    MG_TK_CARET,    /* ^ */
    MG_TK_SEMI,     /* ; */
    MG_TK_ERROR     /* never returned by the lexer: the parser's stand-in for a lexical error */
} mg_tok_kind;

typedef struct mg_token {
    mg_tok_kind kind;
    const char *start; /* into the source text; for strings, includes the quotes */
    size_t len;
    int line, col;
    double num; /* MG_TK_NUMBER */
} mg_token;

typedef struct mg_lexer {
    const char *src;
    size_t len, pos;
    int line, col;
    const char *file; /* for error messages */
} mg_lexer;

void mx_lex_init(mg_lexer *lx, const char *text, size_t len, const char *file);
/* Next token; on a lexical error fills err (MG_ERR_INPUT, exact line:col) and fails. */
mg_status mx_lex_next(mg_lexer *lx, mg_token *tok, mg_error *err);
/* Decoded content of a string token (escapes resolved), malloc'd and NUL-terminated. */
mg_status mx_lex_string_value(const mg_lexer *lx, const mg_token *tok, char **out, mg_error *err);
/* Human description for messages: "'foo'", "number 12", "string", "'{'", "end of file". */
void mx_tok_describe(const mg_token *tok, char *buf, size_t cap);
const char *mx_tok_kind_text(mg_tok_kind k); /* "'{'", "identifier", ... */
/* Length of the valid UTF-8 sequence at s (1..4), or 0 if invalid / truncated. */
size_t mx_utf8_seq(const unsigned char *s, size_t avail, unsigned *cp);

#endif
