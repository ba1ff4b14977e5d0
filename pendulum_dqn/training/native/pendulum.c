/* One control period of the course pendulum, in double precision.
 *
 * The same operations, in the same order, as pendulum_dqn/env/dynamics.py's step_states on
 * NumPy, and compiled without floating-point contraction (-ffp-contract=off), so both
 * give the same bits (tests/test_native.py). The constants arrive precomputed by
 * kernel.py from a PendulumConfig, as dynamics.py computes them.
 */
#include <math.h>
#include <stdint.h>

#include "pendulum.h"

static double angular_acceleration(const PendulumConstants *c, double theta, double thetadot, double torque) {
    return (torque - c->friction * thetadot + c->gravity_torque * sin(theta)) / c->inertia;
}

/* θ wrapped to [-π, π) as numpy.remainder(θ + π, 2π) - π computes it */
static double wrap_angle(double theta) {
    const double period = 2.0 * M_PI;
    double mod = fmod(theta + M_PI, period);
    if (mod != 0.0) {
        if ((mod < 0.0) != (period < 0.0)) mod += period;
    } else {
        mod = copysign(0.0, period);
    }
    return mod - M_PI;
}

double pendulum_step(const PendulumConstants *c, double state[2], int64_t action) {
    const double torque = -c->max_torque + c->torque_step * (double)action;
    const double h = c->substep;
    double theta = state[0], thetadot = state[1];
    for (int64_t s = 0; s < c->substeps; s++) {
        double k1_theta = thetadot;
        double k1_speed = angular_acceleration(c, theta, thetadot, torque);
        double k2_theta = thetadot + 0.5 * h * k1_speed;
        double k2_speed = angular_acceleration(c, theta + 0.5 * h * k1_theta, k2_theta, torque);
        double k3_theta = thetadot + 0.5 * h * k2_speed;
        double k3_speed = angular_acceleration(c, theta + 0.5 * h * k2_theta, k3_theta, torque);
        double k4_theta = thetadot + h * k3_speed;
        double k4_speed = angular_acceleration(c, theta + h * k3_theta, k4_theta, torque);
        theta = theta + (h / 6.0) * (k1_theta + 2.0 * k2_theta + 2.0 * k3_theta + k4_theta);
        thetadot = thetadot + (h / 6.0) * (k1_speed + 2.0 * k2_speed + 2.0 * k3_speed + k4_speed);
    }
    theta = wrap_angle(theta);
    state[0] = theta;
    state[1] = thetadot;
    double reward = fabs(theta) < c->upright_angle ? 1.0 : 0.0;
    return fabs(thetadot) > c->max_speed ? -100.0 : reward;
}

/* LOCKSTEP states at once, each by pendulum_step's operations in its order, so each state's bits
 * are the same. One state's step is a chain of 24 dependent sines (about 430 ns here); stage by
 * stage, the sines of different states are independent and the CPU overlaps them. */
#define LOCKSTEP 8

static void step_together(const PendulumConstants *c, int n, double *states, const int64_t *actions,
                          double *rewards) {
    const double h = c->substep;
    double theta[LOCKSTEP], thetadot[LOCKSTEP], torque[LOCKSTEP];
    double k1_theta[LOCKSTEP], k1_speed[LOCKSTEP], k2_theta[LOCKSTEP], k2_speed[LOCKSTEP];
    double k3_theta[LOCKSTEP], k3_speed[LOCKSTEP], k4_theta[LOCKSTEP], k4_speed[LOCKSTEP];
    for (int i = 0; i < n; i++) {
        torque[i] = -c->max_torque + c->torque_step * (double)actions[i];
        theta[i] = states[2 * i];
        thetadot[i] = states[2 * i + 1];
    }
    for (int64_t s = 0; s < c->substeps; s++) {
        for (int i = 0; i < n; i++) {
            k1_theta[i] = thetadot[i];
            k1_speed[i] = angular_acceleration(c, theta[i], thetadot[i], torque[i]);
        }
        for (int i = 0; i < n; i++) {
            k2_theta[i] = thetadot[i] + 0.5 * h * k1_speed[i];
            k2_speed[i] = angular_acceleration(c, theta[i] + 0.5 * h * k1_theta[i], k2_theta[i], torque[i]);
        }
        for (int i = 0; i < n; i++) {
            k3_theta[i] = thetadot[i] + 0.5 * h * k2_speed[i];
            k3_speed[i] = angular_acceleration(c, theta[i] + 0.5 * h * k2_theta[i], k3_theta[i], torque[i]);
        }
        for (int i = 0; i < n; i++) {
            k4_theta[i] = thetadot[i] + h * k3_speed[i];
            k4_speed[i] = angular_acceleration(c, theta[i] + h * k3_theta[i], k4_theta[i], torque[i]);
        }
        for (int i = 0; i < n; i++) {
            theta[i] = theta[i] + (h / 6.0) * (k1_theta[i] + 2.0 * k2_theta[i] + 2.0 * k3_theta[i] + k4_theta[i]);
            thetadot[i] = thetadot[i] + (h / 6.0) * (k1_speed[i] + 2.0 * k2_speed[i] + 2.0 * k3_speed[i] + k4_speed[i]);
        }
    }
    for (int i = 0; i < n; i++) {
        const double wrapped = wrap_angle(theta[i]);
        states[2 * i] = wrapped;
        states[2 * i + 1] = thetadot[i];
        const double reward = fabs(wrapped) < c->upright_angle ? 1.0 : 0.0;
        rewards[i] = fabs(thetadot[i]) > c->max_speed ? -100.0 : reward;
    }
}

void pendulum_steps(const PendulumConstants *c, int64_t n, double *states, const int64_t *actions, double *rewards) {
    for (int64_t first = 0; first < n; first += LOCKSTEP) {
        const int count = n - first < LOCKSTEP ? (int)(n - first) : LOCKSTEP;
        step_together(c, count, states + 2 * first, actions + first, rewards + first);
    }
}
