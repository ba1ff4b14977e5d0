/* The kernel's short runs from a file of inputs, for tests/test_cpu_targets.py.
 *
 * Built with native/dqn.c and native/pendulum.c for one target (on this machine, or
 * cross-compiled for aarch64 and run under QEMU), it plays what NativeEngine does with the
 * kernel: training episodes from given draws, then greedy episodes of the final network, and
 * writes every array a run ends with. The test compares those bytes across targets.
 *
 * Input (little-endian): n_cases (int64), then per case the PendulumConstants and
 * Hyperparameters structs, int64 runs R, horizon T, episodes E, learning_starts, capacity C,
 * memoize (0/1), evaluation states S, batch B, parameters P, capacities (R) and target periods
 * (R) int64, online weights (R, P) float32; per episode initial states (R, 2) float64, explore
 * (R, T) uint8, random actions (R, T) int64 and replay uniforms (R, T, B) float64; then
 * evaluation states (R, S, 2) float64.
 * Output: per case, per episode rewards (R, T) float64, loss sums (R) float32 and the updates
 * made (int64); the greedy rewards (R, S, T) float64; online, target, exp_avg, exp_avg_sq (R, P).
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pendulum.h"

typedef struct {
    double gamma, learning_rate, weight_decay, beta1, beta2, eps, max_grad_norm;
    int64_t huber, double_q;
} Hyperparameters;

int64_t dqn_parameter_count(void);
int64_t dqn_episode(int64_t n_runs, int64_t horizon, const PendulumConstants *pendulum, const Hyperparameters *hp,
                    int64_t learning_starts, int64_t stored, int64_t updates, double *states, float *online,
                    float *target, float *exp_avg, float *exp_avg_sq, float *replay, const int64_t *capacities,
                    int64_t capacity_max, const int64_t *target_periods, float *target_cache,
                    int64_t *target_stamps, const uint8_t *explore, const int64_t *random_actions,
                    const double *replay_uniforms, double *rewards, float *loss_sums);
void dqn_greedy_rewards(int64_t n_runs, int64_t n_states, int64_t horizon, const PendulumConstants *pendulum,
                        const float *online, double *states, double *rewards);

static FILE *input, *output;

static void *take(size_t bytes) {
    void *data = calloc(bytes ? bytes : 1, 1);
    if (!data || fread(data, 1, bytes, input) != bytes) {
        fprintf(stderr, "driver: the input ends early\n");
        exit(2);
    }
    return data;
}

static void give(const void *data, size_t bytes) {
    if (fwrite(data, 1, bytes, output) != bytes) {
        fprintf(stderr, "driver: cannot write the output\n");
        exit(2);
    }
}

int main(int argc, char **argv) {
    if (argc != 3 || !(input = fopen(argv[1], "rb")) || !(output = fopen(argv[2], "wb"))) {
        fprintf(stderr, "usage: driver INPUT OUTPUT\n");
        return 2;
    }
    int64_t *n_cases = take(sizeof(int64_t));
    for (int64_t c = 0; c < *n_cases; c++) {
        PendulumConstants *pendulum = take(sizeof(PendulumConstants));
        Hyperparameters *hp = take(sizeof(Hyperparameters));
        int64_t *sizes = take(9 * sizeof(int64_t));
        const int64_t R = sizes[0], T = sizes[1], E = sizes[2], learning_starts = sizes[3], C = sizes[4];
        const int64_t memoize = sizes[5], S = sizes[6], B = sizes[7], P = sizes[8];
        if (P != dqn_parameter_count()) {
            fprintf(stderr, "driver: %lld parameters in the input, %lld in the kernel\n", (long long)P,
                    (long long)dqn_parameter_count());
            return 2;
        }
        int64_t *capacities = take(R * sizeof(int64_t)), *periods = take(R * sizeof(int64_t));
        float *online = take(R * P * sizeof(float));
        float *target = malloc(R * P * sizeof(float));
        memcpy(target, online, R * P * sizeof(float));
        float *exp_avg = calloc(R * P, sizeof(float)), *exp_avg_sq = calloc(R * P, sizeof(float));
        float *replay = calloc(R * C * 6, sizeof(float)), *cache = calloc(R * C, sizeof(float));
        int64_t *stamps = malloc(R * C * sizeof(int64_t));
        for (int64_t i = 0; i < R * C; i++) stamps[i] = -1;
        double *rewards = malloc(R * T * sizeof(double));
        float *losses = malloc(R * sizeof(float));
        int64_t stored = 0, updates = 0;
        for (int64_t e = 0; e < E; e++) {
            double *states = take(R * 2 * sizeof(double));
            uint8_t *explore = take(R * T);
            int64_t *random_actions = take(R * T * sizeof(int64_t));
            double *uniforms = take(R * T * B * sizeof(double));
            int64_t made = dqn_episode(R, T, pendulum, hp, learning_starts, stored, updates, states, online, target,
                                       exp_avg, exp_avg_sq, replay, capacities, C, periods, memoize ? cache : 0,
                                       memoize ? stamps : 0, explore, random_actions, uniforms, rewards, losses);
            give(rewards, R * T * sizeof(double));
            give(losses, R * sizeof(float));
            give(&made, sizeof made);
            stored += T;
            updates += made;
            free(states), free(explore), free(random_actions), free(uniforms);
        }
        double *evaluation = take(R * S * 2 * sizeof(double));
        double *greedy = malloc(R * S * T * sizeof(double));
        dqn_greedy_rewards(R, S, T, pendulum, online, evaluation, greedy);
        give(greedy, R * S * T * sizeof(double));
        give(online, R * P * sizeof(float));
        give(target, R * P * sizeof(float));
        give(exp_avg, R * P * sizeof(float));
        give(exp_avg_sq, R * P * sizeof(float));
    }
    return fclose(output) == 0 ? 0 : 2;
}
