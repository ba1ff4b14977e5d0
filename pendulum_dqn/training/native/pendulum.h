/* The pendulum's constants as bindings.py passes them (doubles, then the substep count). */
#ifndef PENDULUM_DQN_PENDULUM_H
#define PENDULUM_DQN_PENDULUM_H
#include <stdint.h>

typedef struct {
    double max_torque;     /* N·m */
    double torque_step;    /* 2·max_torque / (n_actions - 1) */
    double friction;       /* b */
    double gravity_torque; /* m·g·l */
    double inertia;        /* m·l² */
    double substep;        /* dt / substeps */
    double upright_angle;  /* |θ| below earns +1 */
    double max_speed;      /* |θ̇| above costs -100 */
    int64_t substeps;
} PendulumConstants;

/* Advance state (θ, θ̇) in place by one control period; returns the reward of arriving. */
double pendulum_step(const PendulumConstants *c, double state[2], int64_t action);

/* n pendulums: states (n, 2) in place, actions (n,), rewards (n,) out. */
void pendulum_steps(const PendulumConstants *c, int64_t n, double *states, const int64_t *actions, double *rewards);
#endif
