/*
 * mdgen.c - build-time tool: linked with one FMU's adapter, it writes that
 * FMU's modelDescription.xml from the adapter's variable table, so the model
 * description and the binary share one source of truth.
 *
 * usage: <fmu>_mdgen OUTPUT.xml [SOURCE.c ...]
 *
 * The SOURCE files (paths relative to sources/) go into <SourceFiles>: the
 * build passes the list it compiles the binary from and copies into sources/,
 * so the three cannot disagree.
 */
#include <stdio.h>
#include <stdlib.h>

#include "variables.h"

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s OUTPUT.xml [SOURCE.c ...]\n", argv[0]);
        return 2;
    }
    FILE *out = fopen(argv[1], "w");
    if (out == NULL) {
        perror(argv[1]);
        return 1;
    }
    size_t n = 0;
    const VarInfo *t = model_variables(&n);
    ModelData *defaults = calloc(1, model_data_size());
    if (defaults == NULL) {
        fclose(out);
        return 1;
    }
    model_set_defaults(defaults);
    int rc = vars_write_model_description(out, t, n, model_info(), model_identifier(),
                                          model_guid(), defaults,
                                          (const char *const *)(argv + 2));
    free(defaults);
    if (fclose(out) != 0) rc = 1;
    if (rc != 0) fprintf(stderr, "%s: could not write the model description\n", argv[1]);
    return rc;
}
