/* Placeholder until bench/gallery/validate are implemented; its owner replaces this file. */
#include "cli.h"

#include <stdio.h>

const char *const help_bench = "usage: migumi bench DIR ... (not implemented yet)\n";
const char *const help_gallery = "usage: migumi gallery DIR ... (not implemented yet)\n";
const char *const help_validate = "usage: migumi validate FILE... (not implemented yet)\n";

int cmd_bench(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi bench: not implemented yet\n");
    return EXIT_FAIL;
}

int cmd_gallery(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi gallery: not implemented yet\n");
    return EXIT_FAIL;
}

int cmd_validate(int argc, char **argv)
{
    (void)argc;
    (void)argv;
    fprintf(stderr, "migumi validate: not implemented yet\n");
    return EXIT_FAIL;
}
