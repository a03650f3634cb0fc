/*
 * vehicle_vars.h - the vehicle's parameters as FMU variables, shared by the
 * AUVPlant (true vehicle) and AUVController (estimated vehicle) adapters, so
 * both FMUs name them alike and a satsta preset applies to either by name
 * (cosim.fmu_params.vehicle_parameters writes the same names).
 *
 * VEHICLE_PARAM_VARS(T, P) expands to the VarInfo entries of the VehicleParams
 * field P of the adapter's ModelData type T. Value references 1000-1999.
 */
#ifndef SHARED_VEHICLE_VARS_H
#define SHARED_VEHICLE_VARS_H

#include "../fmi2/variables.h"
#include "../vehicle/vehicle.h"

#define VP_REAL_(NAME, VR, T, FIELD, UNIT, DESC)                                                \
    {NAME, VR, MODEL_TYPE_REAL, VAR_PARAMETER, VAR_FIXED, VAR_INITIAL_EXACT, offsetof(T, FIELD),  \
     UNIT, DESC, 1, 0}
#define VP_BOOL_(NAME, VR, T, FIELD, DESC)                                                      \
    {NAME, VR, MODEL_TYPE_BOOLEAN, VAR_PARAMETER, VAR_FIXED, VAR_INITIAL_EXACT,                  \
     offsetof(T, FIELD), NULL, DESC, 1, 0}
#define VP_INERTIA_(I, J, VR, T, P)                                                             \
    VP_REAL_("inertia[" #I "," #J "]", VR, T, P.inertia[(I) - 1][(J) - 1], "kg.m2",              \
             "inertia tensor about the centre of gravity, body axes")
#define VP_VEC3_(NAME, VR, T, FIELD, UNIT, DESC)                                                \
    VP_REAL_(NAME "[1]", (VR) + 0, T, FIELD[0], UNIT, DESC),                                     \
    VP_REAL_(NAME "[2]", (VR) + 1, T, FIELD[1], UNIT, DESC),                                     \
    VP_REAL_(NAME "[3]", (VR) + 2, T, FIELD[2], UNIT, DESC)
#define VP_VEC6_(NAME, VR, T, FIELD, UL, UA, DESC)                                              \
    VP_REAL_(NAME "[1]", (VR) + 0, T, FIELD[0], UL, DESC),                                       \
    VP_REAL_(NAME "[2]", (VR) + 1, T, FIELD[1], UL, DESC),                                       \
    VP_REAL_(NAME "[3]", (VR) + 2, T, FIELD[2], UL, DESC),                                       \
    VP_REAL_(NAME "[4]", (VR) + 3, T, FIELD[3], UA, DESC),                                       \
    VP_REAL_(NAME "[5]", (VR) + 4, T, FIELD[4], UA, DESC),                                       \
    VP_REAL_(NAME "[6]", (VR) + 5, T, FIELD[5], UA, DESC)
#define VP_ACTUATED_(I, T, P)                                                                   \
    VP_BOOL_("actuated[" #I "]", 1049 + (I), T, P.actuated[(I) - 1],                             \
             "the thruster set must be able to actuate this DOF")
#define VP_THRUSTER_(K, T, P)                                                                   \
    VP_VEC3_("thruster[" #K "].position", 1100 + 10 * ((K) - 1), T, P.thruster[(K) - 1].position, \
             "m", "thruster position in the body frame"),                                       \
    VP_VEC3_("thruster[" #K "].direction", 1103 + 10 * ((K) - 1), T,                             \
             P.thruster[(K) - 1].direction, NULL, "unit vector of positive thrust, body frame"), \
    VP_REAL_("thruster[" #K "].f_min", 1106 + 10 * ((K) - 1), T, P.thruster[(K) - 1].f_min, "N",  \
             "lower force limit"),                                                              \
    VP_REAL_("thruster[" #K "].f_max", 1107 + 10 * ((K) - 1), T, P.thruster[(K) - 1].f_max, "N",  \
             "upper force limit"),                                                              \
    VP_REAL_("thruster[" #K "].time_constant", 1108 + 10 * ((K) - 1), T,                         \
             P.thruster[(K) - 1].time_constant, "s", "first-order thrust lag (0: none)")

#define VEHICLE_PARAM_VARS(T, P)                                                                \
    VP_REAL_("mass", 1000, T, P.mass, "kg", "rigid-body mass"),                                  \
    VP_INERTIA_(1, 1, 1001, T, P), VP_INERTIA_(1, 2, 1002, T, P), VP_INERTIA_(1, 3, 1003, T, P), \
    VP_INERTIA_(2, 1, 1004, T, P), VP_INERTIA_(2, 2, 1005, T, P), VP_INERTIA_(2, 3, 1006, T, P), \
    VP_INERTIA_(3, 1, 1007, T, P), VP_INERTIA_(3, 2, 1008, T, P), VP_INERTIA_(3, 3, 1009, T, P), \
    VP_VEC3_("r_g", 1010, T, P.r_g, "m", "centre of gravity w.r.t. the body origin"),            \
    VP_VEC3_("r_b", 1013, T, P.r_b, "m", "centre of buoyancy w.r.t. the body origin"),           \
    VP_REAL_("gravity", 1016, T, P.gravity, "m/s2", "gravitational acceleration"),               \
    VP_REAL_("buoyancy", 1017, T, P.buoyancy, "N", "buoyancy force B (weight is mass*gravity)"), \
    VP_VEC6_("added_mass", 1020, T, P.added_mass, "kg", "kg.m2",                                 \
             "diagonal added mass, M_A = diag(added_mass)"),                                    \
    VP_VEC6_("linear_damping", 1030, T, P.linear_damping, "N.s/m", "N.m.s/rad",                  \
             "diagonal linear damping"),                                                        \
    VP_VEC6_("quadratic_damping", 1040, T, P.quadratic_damping, "N.s2/m2", "N.m.s2/rad2",        \
             "diagonal quadratic damping, D = D_l + D_q |nu|"),                                 \
    VP_ACTUATED_(1, T, P), VP_ACTUATED_(2, T, P), VP_ACTUATED_(3, T, P),                         \
    VP_ACTUATED_(4, T, P), VP_ACTUATED_(5, T, P), VP_ACTUATED_(6, T, P),                         \
    {"n_thrusters", 1060, MODEL_TYPE_INTEGER, VAR_PARAMETER, VAR_FIXED, VAR_INITIAL_EXACT,        \
     offsetof(T, P.n_thrusters), NULL, "number of thrusters in use (thruster[1..n])", 1,         \
     VEH_MAX_THRUSTERS},                                                                        \
    VP_THRUSTER_(1, T, P), VP_THRUSTER_(2, T, P), VP_THRUSTER_(3, T, P),                         \
    VP_THRUSTER_(4, T, P), VP_THRUSTER_(5, T, P), VP_THRUSTER_(6, T, P),                         \
    VP_THRUSTER_(7, T, P), VP_THRUSTER_(8, T, P), VP_THRUSTER_(9, T, P),                         \
    VP_THRUSTER_(10, T, P), VP_THRUSTER_(11, T, P), VP_THRUSTER_(12, T, P)

/* Append the FMU variable(s) to a vehicle_validate message about a thruster. */
MODEL_API void vehicle_vars_name_message(char *msg, size_t n, int n_thrusters);

#endif /* SHARED_VEHICLE_VARS_H */
