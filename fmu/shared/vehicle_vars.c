/*
 * vehicle_vars.c - FMU variable names in the vehicle's validation messages.
 *
 * vehicle_validate names thrusters 0-based, as satsta does ("thruster[2] (T3).direction:
 * ..."); an FMU user sets "thruster[3].direction[1..3]". This appends the FMU variable.
 */
#include "vehicle_vars.h"

#include <stdio.h>
#include <string.h>

void vehicle_vars_name_message(char *msg, size_t n, int n_thrusters) {
    size_t len = strlen(msg);
    if (len + 1 >= n) return;
    if (strncmp(msg, "thruster: ", 10) == 0) {
        snprintf(msg + len, n - len,
                 " (FMU variables n_thrusters = %d, thruster[1..%d].position, "
                 "thruster[1..%d].direction, actuated[1..6])",
                 n_thrusters, n_thrusters, n_thrusters);
        return;
    }
    int k = 0, used = 0;
    if (sscanf(msg, "thruster[%d]%n", &k, &used) != 1 || used == 0) return;
    const char *rest = msg + used;
    if (rest[0] == ' ' && rest[1] == '(') { /* skip the thruster's name: " (T3)" */
        rest = strchr(rest, ')');
        if (rest == NULL) return;
        rest++;
    }
    char field[32] = "";
    if (*rest == '.') {
        size_t flen = strcspn(rest + 1, ":");
        if (flen >= sizeof field) flen = sizeof field - 1;
        memcpy(field, rest + 1, flen);
        field[flen] = '\0';
    }
    snprintf(msg + len, n - len, " (FMU variable%s thruster[%d].%s)", field[0] ? "" : "s",
             k + 1, field[0] ? field : "*");
}
