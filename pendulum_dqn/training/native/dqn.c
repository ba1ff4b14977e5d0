/* DQN episodes for R independent runs, each run's whole step in one place.
 *
 * What pendulum_dqn/training/engines.py's torch engine does with batched tensors, written per run
 * so that one run's weights, optimizer state, activations and replay ring (~650 KB) stay
 * in the core's caches through its episode (L2 on a 2 MiB-L2 Xeon; partly L3 where L2 is 512 KiB).
 * The network is 2 → H → H → A (tanh, tanh,
 * linear); sizes are compile-time constants (-DHIDDEN, -DN_ACTIONS, -DBATCH), so every
 * loop has a fixed trip count that the compiler unrolls.
 *
 * One source for every CPU, and the same bits on every CPU (tests/test_cpu_targets.py):
 * - the vector width follows the target's registers (NV floats: 16 on AVX-512, 8 on AVX2,
 *   4 on NEON and SSE), and so does the register blocking (ACCUMULATORS);
 * - every fused multiply-add is written (fma_v) and the file is compiled with
 *   -ffp-contract=off, so no a·b + c is fused or not at the compiler's choice; where the
 *   CPU has no FMA (x86-64-v2) fma_v is libm's correctly rounded fmaf, lane by lane: the
 *   same bits, many times slower;
 * - no approximate instruction (no rcp14, no rsqrt): divisions and square roots are IEEE's;
 * - each output element of a layer sums over k in order, whatever the width, and the
 *   sums across a vector (q_at, the clip's norm) run over LANES = 16 logical lanes, which a
 *   narrower target keeps as LANES / NV vectors, so their order is the same on every target;
 * - no floating-point mode is changed: denormals stay IEEE's gradual underflow, and Adam's
 *   moments are flushed to zero in code below FLT_MIN (adamw), which is what made the
 *   hardware flush (FTZ/DAZ) pay, the same way on every CPU.
 * pendulum.c is double precision, compiled the same way.
 *
 * simd.h holds everything that differs by target: the vectors and the six operations on them.
 *
 * The slow twins: the torch engine and agent/reference.py (tests/test_native.py, tests/test_trainer.py).
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include "pendulum.h"

#include "simd.h"

/* Sizes. HIDDEN, N_ACTIONS and BATCH come from the compiler's command line (build.py); the
 * comments' formulas write them H, A and B. */
#define LANES 16                                                   /* logical lanes of the cross-lane sums */
#define PARTS (LANES / NV)                                         /* vectors per logical one */
#define HIDDEN_VECTORS (HIDDEN / NV)                               /* vectors per hidden row */
#define PADDED_ACTIONS (((N_ACTIONS + LANES - 1) / LANES) * LANES) /* actions padded to whole logical vectors */
#define ACTION_VECTORS (PADDED_ACTIONS / NV)                       /* vectors per padded row of Q values */
#define TRANSITION 6                                               /* a replay transition: θ, θ̇, a, r, θ', θ̇' */
#define PREFETCH_CAPACITY 32768 /* rings of this many transitions or more fetch each minibatch a step ahead */
#define BLOCK_ROWS (ACCUMULATORS / COLUMN_BLOCK)                   /* rows of a hidden layer's register block */
/* rows per block of the output layer: ACTION_VECTORS accumulators a row, beside a k's ACTION_VECTORS
 * weights and a broadcast */
#define OUTPUT_FIT_FREE ((REGISTERS - ACTION_VECTORS - 1) / ACTION_VECTORS)
#define OUTPUT_FIT_ACCUMULATED (ACCUMULATORS / ACTION_VECTORS)
#define OUTPUT_FIT (OUTPUT_FIT_FREE < OUTPUT_FIT_ACCUMULATED ? OUTPUT_FIT_FREE : OUTPUT_FIT_ACCUMULATED)
#define OUTPUT_ROWS (OUTPUT_FIT > 0 ? OUTPUT_FIT : 1)

#if HIDDEN % LANES != 0
#error "HIDDEN must be a multiple of 16"
#endif
#if HIDDEN_VECTORS % COLUMN_BLOCK != 0
#error "HIDDEN must be a whole number of register blocks"
#endif

/* One run's parameters as one row of floats; each block starts on a whole logical vector, so
 * the offsets are the same on every target. Blocks: w1 (2, H), b1 (H), w2 (H, H), b2 (H),
 * w3ᵀ (A, H), b3 (A). The output weights are stored transposed, as nn.Linear does, so that
 * Q at one action and its gradient are rows; bindings.py turns them back to the package's
 * (in, out) shapes. */
#define WHOLE(n) ((((n) + LANES - 1) / LANES) * LANES)
#define OFF_W1 0
#define OFF_B1 (OFF_W1 + WHOLE(2 * HIDDEN))
#define OFF_W2 (OFF_B1 + WHOLE(HIDDEN))
#define OFF_B2 (OFF_W2 + WHOLE(HIDDEN * HIDDEN))
#define OFF_W3 (OFF_B2 + WHOLE(HIDDEN))
#define OFF_B3 (OFF_W3 + WHOLE(HIDDEN * N_ACTIONS))
#define N_PARAMETERS (OFF_B3 + WHOLE(N_ACTIONS))

/* bindings.py's Hyperparameters (checked against these offsets by dqn_struct_offsets): the
 * optimizer's terms (weight_decay 0 for Adam), the global-norm clip (0: none), and the two
 * switches of the loss and the targets. */
typedef struct {
    double gamma, learning_rate, weight_decay, beta1, beta2, eps, max_grad_norm;
    int64_t huber, double_q;
} Hyperparameters;

/* What one update and one greedy step of a minibatch read and write: the minibatch's transitions,
 * each layer's activations and gradients, the padded output weights, the gradient. */
typedef struct {
    float observations[BATCH * 2], next_observations[BATCH * 2], rewards[BATCH], targets[BATCH], grad_q[BATCH];
    int64_t actions[BATCH];
    float hidden1[BATCH * HIDDEN] __attribute__((aligned(64)));
    float hidden2[BATCH * HIDDEN] __attribute__((aligned(64)));
    float grad_z2[BATCH * HIDDEN] __attribute__((aligned(64)));
    float grad_z1[BATCH * HIDDEN] __attribute__((aligned(64)));
    int64_t slots[BATCH];   /* the replay slot of each minibatch row */
    int64_t pending[BATCH]; /* rows whose target max is computed afresh */
    float pending_observations[BATCH * 2], pending_max[BATCH];
    float w2_transposed[HIDDEN * HIDDEN] __attribute__((aligned(64)));
    float w3_padded[HIDDEN * PADDED_ACTIONS] __attribute__((aligned(64))); /* the target's w3, (H, padded A) */
    float b3_padded[PADDED_ACTIONS] __attribute__((aligned(64)));
    int64_t padded_version; /* the target version w3_padded holds; -1: none */
    float online_w3_padded[HIDDEN * PADDED_ACTIONS] __attribute__((aligned(64))); /* double Q: the online one's */
    float online_b3_padded[PADDED_ACTIONS] __attribute__((aligned(64)));
    int64_t next_actions[BATCH]; /* double Q: the online argmax at s' */
    double step_rewards[BATCH];  /* greedy episodes: one step's rewards */
    float gradient[N_PARAMETERS] __attribute__((aligned(64)));
} Workspace;

/* One workspace per thread (a minibatch's activations and gradients, ~150 KB): each entry point
 * below hands it down, so every function that reads or writes it says so in its arguments. */
static _Thread_local Workspace workspace;

/* This thread's workspace. The empty asm hides where the pointer comes from: without it the compiler
 * specializes the callees on the thread-local's address, and in a shared library each use of that
 * address is a call to __tls_get_addr, which it made inside their loops (13 calls in dqn_episode alone). */
static inline Workspace *this_threads_workspace(void) {
    Workspace *ws = &workspace;
    __asm__("" : "+r"(ws));
    return ws;
}

/* The file reads top-down, from the episode to the lanes: its static functions, declared here. */
static inline int64_t replay_slot(double u, int64_t size);
static void prefetch_minibatch(const float *ring, const float *cache, const int64_t *stamps, const double *u,
                               int64_t size);
static inline void load_transition(Workspace *ws, int i, const float *row);
static float update_gradient(Workspace *ws, const float *online, const float *target, const Hyperparameters *hp,
                             float *cache, int64_t *stamps, int64_t version);
static void td_targets(Workspace *ws, const float *target, double gamma, float *cache, int64_t *stamps,
                       int64_t version);
static void double_q_targets(Workspace *ws, const float *online, const float *target, double gamma);
static float td_loss_and_gradient(Workspace *ws, const float *p, int huber);
static inline __attribute__((always_inline)) void gradient_w2_rows(Workspace *ws, float *grad, int k0, const int rows);
static void clip_gradient(float *g, double max_norm);
static void adamw(float *restrict p, float *restrict m, float *restrict v, const float *restrict g,
                  const Hyperparameters *hp, int64_t step);
static double power(double x, int64_t n);
static int64_t greedy_action(const float *p, const double state[2]);
static int64_t greedy_action_and_value(const float *p, const double state[2], float *value);
static int64_t scan_argmax(const float *q);
static inline float q_at(const float *p, const float *h2, int64_t a);
static void pad_output_layer(const float *p, float *w3_padded, float *b3_padded);
static void input_layer(const float *p, const float *x, int n, float *out);
static void hidden_layer(const float *in, const float *w, const float *bias, const float *derivative_of,
                         int tanh_of, float *out, int64_t n);
static inline __attribute__((always_inline)) void hidden_rows(const float *in, const float *w, const float *bias,
                                                              const float *derivative_of, int tanh_of, float *out,
                                                              const int rows);
static void output_layer(const float *h2, const float *w3_padded, const float *b3_padded, int64_t n,
                         float *max_out, int64_t *argmax_out);
static inline __attribute__((always_inline)) void output_rows(const float *h2, const float *w3_padded,
                                                              const float *b3_padded, float *max_out,
                                                              int64_t *argmax_out, const int rows);
static inline int64_t first_argmax(const vf q[ACTION_VECTORS]);
static inline vf tanh_v(vf x);
static inline float sum_lanes(const vf parts[PARTS]);

/* ---- the episode: act, store, learn, for each run in turn ---- */

/* One training episode of `horizon` steps for each of n_runs runs; returns the number
 * of gradient steps each run made (the same for all).
 *
 * Per run r: states (2) in/out; online, target, exp_avg, exp_avg_sq (N_PARAMETERS);
 * replay (capacity_max, TRANSITION) of which the first capacities[r] rows are its ring;
 * target_cache (capacity_max) float and target_stamps (capacity_max) int64 for
 * td_targets, or NULL to compute every target afresh; explore and random_actions
 * (horizon); replay_uniforms (horizon, B); rewards (horizon) and loss_sums (1) out.
 * `stored` transitions are in every ring and `updates` gradient steps were made before
 * this episode.
 */
int64_t dqn_episode(int64_t n_runs, int64_t horizon, const PendulumConstants *pendulum,
                    const Hyperparameters *hp, int64_t learning_starts, int64_t stored, int64_t updates,
                    double *states, float *online, float *target, float *exp_avg, float *exp_avg_sq,
                    float *replay, const int64_t *capacities, int64_t capacity_max, const int64_t *target_periods,
                    float *target_cache, int64_t *target_stamps, const uint8_t *explore, const int64_t *random_actions,
                    const double *replay_uniforms,
                    double *rewards, float *loss_sums) {
    Workspace *ws = this_threads_workspace();
    int64_t made = 0;
    for (int64_t r = 0; r < n_runs; r++) {
        float *p = online + r * N_PARAMETERS, *pt = target + r * N_PARAMETERS;
        float *ring = replay + r * capacity_max * TRANSITION;
        double *state = states + 2 * r;
        const int64_t capacity = capacities[r], period = target_periods[r];
        /* a target re-copied after every step is never reused, nor one valued at the online argmax */
        float *cache = target_cache && period > 1 && !hp->double_q ? target_cache + r * capacity_max : 0;
        int64_t *stamps = cache ? target_stamps + r * capacity_max : 0;
        float loss_sum = 0.0f;
        ws->padded_version = -1;  /* this run's target is not the one padded last */
        made = 0;
        for (int64_t t = 0; t < horizon; t++) {
            /* Choose action a using an ε-greedy policy based on Q(s, a; θ) (the draws are Python's) */
            const int64_t action = explore[r * horizon + t] ? random_actions[r * horizon + t]
                                                             : greedy_action(p, state);
            /* Execute action a and observe reward r and next state s'; store (s, a, r, s') in D */
            const int64_t slot = (stored + t) % capacity;
            float *row = ring + slot * TRANSITION;
            if (stamps) stamps[slot] = -1;
            row[0] = (float)state[0];
            row[1] = (float)state[1];
            const double reward = pendulum_step(pendulum, state, action);
            row[2] = (float)action;
            row[3] = (float)reward;
            row[4] = (float)state[0];
            row[5] = (float)state[1];
            rewards[r * horizon + t] = reward;

            const int64_t size = stored + t + 1 < capacity ? stored + t + 1 : capacity;
            if (stored + t + 1 < learning_starts) continue; /* learning starts once D holds a minibatch */
            /* Sample a minibatch of transitions (s_i, a_i, r_i, s'_i) from D, uniformly */
            const double *u = replay_uniforms + (r * horizon + t) * BATCH;
            for (int i = 0; i < BATCH; i++) {
                ws->slots[i] = replay_slot(u[i], size);
                load_transition(ws, i, ring + ws->slots[i] * TRANSITION);
            }
            if (capacity >= PREFETCH_CAPACITY && t + 1 < horizon)
                prefetch_minibatch(ring, cache, stamps, u + BATCH, size < capacity ? size + 1 : capacity);
            /* Set y_i = r_i + γ max_a' Q(s'_i, a'; θ⁻) and update θ by minimizing
             * (1/|B|) Σ_i (y_i − Q(s_i, a_i; θ))²; the target in use was copied after update ⌊(u − 1)/period⌋·period, u this update's number */
            loss_sum += update_gradient(ws, p, pt, hp, cache, stamps, (updates + made) / period);
            made++;
            adamw(p, exp_avg + r * N_PARAMETERS, exp_avg_sq + r * N_PARAMETERS, ws->gradient, hp, updates + made);
            /* Every C steps, update θ⁻ ← θ */
            if ((updates + made) % period == 0) memcpy(pt, p, N_PARAMETERS * sizeof(float));
        }
        loss_sums[r] = loss_sum;
    }
    return made;
}

/* The replay slot a uniform draw u ∈ [0, 1) picks among `size` stored transitions: ⌊u·size⌋, which can
 * round up to size. */
static inline int64_t replay_slot(double u, int64_t size) {
    const int64_t index = (int64_t)(u * (double)size);
    return index < size ? index : size - 1;
}

/* Ask the caches for the next step's minibatch (its uniforms u (B), over `size` transitions) while this
 * step's update runs: its replay rows and, with memoized targets, their cached values and stamps. A
 * ring this large (2.4 MB at 100,000 transitions, 3.6 MB with the targets' memo) misses L2 on nearly
 * every draw; a 10,000-transition ring stays in it, and is left to the hardware. */
static void prefetch_minibatch(const float *ring, const float *cache, const int64_t *stamps, const double *u,
                               int64_t size) {
    for (int i = 0; i < BATCH; i++) {
        const int64_t slot = replay_slot(u[i], size);
        __builtin_prefetch(ring + slot * TRANSITION);
        __builtin_prefetch(ring + slot * TRANSITION + TRANSITION - 1); /* a row can straddle two lines */
        if (stamps) {
            __builtin_prefetch(stamps + slot);
            __builtin_prefetch(cache + slot);
        }
    }
}

/* ---- greedy evaluation: many states through one network, BATCH at a time ---- */

/* Greedy episodes of n_runs networks (R, N_PARAMETERS), each from its n_states states
 * (R, S, 2), stepped in place, for `horizon` steps; rewards (R, S, horizon) out. The
 * states go through the network B at a time, as a minibatch does. */
void dqn_greedy_rewards(int64_t n_runs, int64_t n_states, int64_t horizon, const PendulumConstants *pendulum,
                        const float *online, double *states, double *rewards) {
    Workspace *ws = this_threads_workspace();
    for (int64_t r = 0; r < n_runs; r++) {
        const float *p = online + r * N_PARAMETERS;
        pad_output_layer(p, ws->w3_padded, ws->b3_padded);
        ws->padded_version = -1;  /* the padding now holds an online network, not a target */
        for (int64_t first = 0; first < n_states; first += BATCH) {
            const int64_t n = n_states - first < BATCH ? n_states - first : BATCH;
            double *chunk = states + (r * n_states + first) * 2;
            for (int64_t t = 0; t < horizon; t++) {
                for (int64_t i = 0; i < 2 * n; i++) ws->observations[i] = (float)chunk[i];
                input_layer(p, ws->observations, n, ws->hidden1);
                hidden_layer(ws->hidden1, p + OFF_W2, p + OFF_B2, 0, 1, ws->hidden2, n);
                output_layer(ws->hidden2, ws->w3_padded, ws->b3_padded, n, 0, ws->actions);
                pendulum_steps(pendulum, n, chunk, ws->actions, ws->step_rewards);
                for (int64_t i = 0; i < n; i++)
                    rewards[((r * n_states + first + i) * horizon) + t] = ws->step_rewards[i];
            }
        }
    }
}

/* max_a Q(s, a) of n_runs networks (R, N_PARAMETERS), each at its n_states states (R, S, 2)
 * float64; values (R, S) out, as greedy_action computes them. */
void dqn_greedy_values(int64_t n_runs, int64_t n_states, const float *online, const double *states, float *values) {
    for (int64_t r = 0; r < n_runs; r++)
        for (int64_t i = 0; i < n_states; i++)
            greedy_action_and_value(online + r * N_PARAMETERS, states + (r * n_states + i) * 2,
                                    values + r * n_states + i);
}

/* The greedy actions of one network at n states (n, 2) float64. */
void dqn_greedy_actions(const float *online, int64_t n, const double *states, int64_t *actions) {
    for (int64_t i = 0; i < n; i++) actions[i] = greedy_action(online, states + 2 * i);
}

/* ---- one update: a minibatch's TD targets, loss and gradient, then AdamW ---- */

/* Transition i of the minibatch in ws from a replay row (θ, θ̇, a, r, θ', θ̇'). */
static inline void load_transition(Workspace *ws, int i, const float *row) {
    ws->observations[2 * i] = row[0];
    ws->observations[2 * i + 1] = row[1];
    ws->actions[i] = (int64_t)row[2];
    ws->rewards[i] = row[3];
    ws->next_observations[2 * i] = row[4];
    ws->next_observations[2 * i + 1] = row[5];
}

/* The minibatch's targets (memoized as td_targets says, unless double Q), its loss, and its
 * gradient, clipped if asked, into ws.gradient; returns the loss. */
static float update_gradient(Workspace *ws, const float *online, const float *target, const Hyperparameters *hp,
                             float *cache, int64_t *stamps, int64_t version) {
    if (hp->double_q)
        double_q_targets(ws, online, target, hp->gamma);
    else
        td_targets(ws, target, hp->gamma, cache, stamps, version);
    const float loss = td_loss_and_gradient(ws, online, (int)hp->huber);
    if (hp->max_grad_norm > 0.0) clip_gradient(ws->gradient, hp->max_grad_norm);
    return loss;
}

/* The minibatch's TD targets r + γ·max_a Q_target(s', a) into ws.targets.
 *
 * With `cache` (one float per replay slot) and `stamps` (the target version each was
 * computed with; -1 for none), a row whose slot was computed with this `version` of the
 * target reuses it: between two copies of the target, a standard run draws each of its
 * 10,000 transitions about 1.3 times, a run without replay each of its 128 about 100
 * times. A row is computed by the same operations whichever rows share its block, so the
 * reused values are the same bits (tests/test_native.py). */
static void td_targets(Workspace *ws, const float *target, double gamma, float *cache, int64_t *stamps,
                       int64_t version) {
    if (ws->padded_version != version || version < 0) {
        pad_output_layer(target, ws->w3_padded, ws->b3_padded);
        ws->padded_version = version;
    }
    int n = 0;
    for (int i = 0; i < BATCH; i++) {
        if (cache && stamps[ws->slots[i]] == version) {
            ws->targets[i] = cache[ws->slots[i]];
        } else {
            ws->pending[n] = i;
            ws->pending_observations[2 * n] = ws->next_observations[2 * i];
            ws->pending_observations[2 * n + 1] = ws->next_observations[2 * i + 1];
            n++;
        }
    }
    input_layer(target, ws->pending_observations, n, ws->hidden1);
    hidden_layer(ws->hidden1, target + OFF_W2, target + OFF_B2, 0, 1, ws->hidden2, n);
    output_layer(ws->hidden2, ws->w3_padded, ws->b3_padded, n, ws->pending_max, 0);
    for (int j = 0; j < n; j++) {
        const int64_t i = ws->pending[j];
        ws->targets[i] = ws->pending_max[j];
        if (cache) {
            cache[ws->slots[i]] = ws->pending_max[j];
            stamps[ws->slots[i]] = version;
        }
    }
    const float g = (float)gamma;
    for (int i = 0; i < BATCH; i++) ws->targets[i] = g * ws->targets[i] + ws->rewards[i];
}

/* Double DQN's r + γ·Q_target(s', argmax_a Q_online(s', a)) into ws.targets. The online
 * network changes with every update, so nothing here is reused from step to step. */
static void double_q_targets(Workspace *ws, const float *online, const float *target, double gamma) {
    pad_output_layer(online, ws->online_w3_padded, ws->online_b3_padded);
    input_layer(online, ws->next_observations, BATCH, ws->hidden1);
    hidden_layer(ws->hidden1, online + OFF_W2, online + OFF_B2, 0, 1, ws->hidden2, BATCH);
    output_layer(ws->hidden2, ws->online_w3_padded, ws->online_b3_padded, BATCH, 0, ws->next_actions);
    input_layer(target, ws->next_observations, BATCH, ws->hidden1);
    hidden_layer(ws->hidden1, target + OFF_W2, target + OFF_B2, 0, 1, ws->hidden2, BATCH);
    const float g = (float)gamma;
    for (int i = 0; i < BATCH; i++)
        ws->targets[i] = g * q_at(target, ws->hidden2 + i * HIDDEN, ws->next_actions[i]) + ws->rewards[i];
}

/* The TD loss of the minibatch in ws, and its gradient into ws.gradient: the mean of the
 * squared errors e², or with `huber` of the Huber loss with δ = 1 (e²/2 where |e| < 1,
 * |e| − 1/2 elsewhere, as torch's smooth_l1_loss), whose dL/dQ is e clipped to [−1, 1]. */
static float td_loss_and_gradient(Workspace *ws, const float *p, int huber) {
    float *grad = ws->gradient;
    input_layer(p, ws->observations, BATCH, ws->hidden1);
    hidden_layer(ws->hidden1, p + OFF_W2, p + OFF_B2, 0, 1, ws->hidden2, BATCH);

    /* Q at the taken action only: dL/dQ is zero at every other action */
    float loss = 0.0f;
    for (int i = 0; i < BATCH; i++) {
        const float error = q_at(p, ws->hidden2 + i * HIDDEN, ws->actions[i]) - ws->targets[i];
        if (!huber) {
            loss += error * error;
            ws->grad_q[i] = error * (2.0f / BATCH);
        } else if (fabsf(error) < 1.0f) {
            loss += 0.5f * error * error;
            ws->grad_q[i] = error * (1.0f / BATCH);
        } else {
            loss += fabsf(error) - 0.5f;
            ws->grad_q[i] = (error > 0.0f ? 1.0f : -1.0f) * (1.0f / BATCH);
        }
    }

    /* output layer: grad_w3ᵀ[a] = Σ_i grad_q·h2 over the rows that took a;
     * grad_z2 = grad_q·w3ᵀ[a]·(1 − h2²) */
    memset(grad + OFF_W3, 0, N_ACTIONS * HIDDEN * sizeof(float));
    memset(grad + OFF_B3, 0, N_ACTIONS * sizeof(float));
    for (int i = 0; i < BATCH; i++) {
        const int64_t a = ws->actions[i];
        const float g = ws->grad_q[i];
        const vf gv = splat(g);
        for (int v = 0; v < HIDDEN_VECTORS; v++) {
            vf h = LOAD(ws->hidden2 + i * HIDDEN + v * NV);
            vf dh = LOAD(p + OFF_W3 + a * HIDDEN + v * NV) * gv;
            STORE(ws->grad_z2 + i * HIDDEN + v * NV, fma_v(-(dh * h), h, dh));
            STORE(grad + OFF_W3 + a * HIDDEN + v * NV, fma_v(h, gv, LOAD(grad + OFF_W3 + a * HIDDEN + v * NV)));
        }
        grad[OFF_B3 + a] += g;
    }

    /* second layer: grad_w2 = h1ᵀ · grad_z2, in register blocks of BLOCK_ROWS rows × COLUMN_BLOCK vectors */
    for (int k0 = 0; k0 + BLOCK_ROWS <= HIDDEN; k0 += BLOCK_ROWS) gradient_w2_rows(ws, grad, k0, BLOCK_ROWS);
    if (HIDDEN % BLOCK_ROWS) gradient_w2_rows(ws, grad, HIDDEN - HIDDEN % BLOCK_ROWS, HIDDEN % BLOCK_ROWS);
    /* grad_b2 = Σ_i grad_z2, a column block at a time: COLUMN_BLOCK sums side by side, each over i in order */
    for (int c0 = 0; c0 < HIDDEN_VECTORS; c0 += COLUMN_BLOCK) {
        vf acc[COLUMN_BLOCK];
        for (int c = 0; c < COLUMN_BLOCK; c++) acc[c] = splat(0.0f);
        for (int i = 0; i < BATCH; i++)
            for (int c = 0; c < COLUMN_BLOCK; c++) acc[c] += LOAD(ws->grad_z2 + i * HIDDEN + (c0 + c) * NV);
        for (int c = 0; c < COLUMN_BLOCK; c++) STORE(grad + OFF_B2 + (c0 + c) * NV, acc[c]);
    }

    /* first layer: grad_z1 = grad_z2 · w2ᵀ · (1 − h1²); grad_w1 = xᵀ · grad_z1 */
    transpose(p + OFF_W2, HIDDEN, ws->w2_transposed, HIDDEN, HIDDEN, HIDDEN);
    hidden_layer(ws->grad_z2, ws->w2_transposed, 0, ws->hidden1, 0, ws->grad_z1, BATCH);
    for (int c0 = 0; c0 < HIDDEN_VECTORS; c0 += COLUMN_BLOCK) {  /* 3 × COLUMN_BLOCK sums side by side */
        vf w0[COLUMN_BLOCK], w1[COLUMN_BLOCK], b[COLUMN_BLOCK];
        for (int c = 0; c < COLUMN_BLOCK; c++) w0[c] = w1[c] = b[c] = splat(0.0f);
        for (int i = 0; i < BATCH; i++) {
            const vf x0 = splat(ws->observations[2 * i]), x1 = splat(ws->observations[2 * i + 1]);
            for (int c = 0; c < COLUMN_BLOCK; c++) {
                vf d = LOAD(ws->grad_z1 + i * HIDDEN + (c0 + c) * NV);
                w0[c] = fma_v(d, x0, w0[c]);
                w1[c] = fma_v(d, x1, w1[c]);
                b[c] += d;
            }
        }
        for (int c = 0; c < COLUMN_BLOCK; c++) {
            STORE(grad + OFF_W1 + (c0 + c) * NV, w0[c]);
            STORE(grad + OFF_W1 + HIDDEN + (c0 + c) * NV, w1[c]);
            STORE(grad + OFF_B1 + (c0 + c) * NV, b[c]);
        }
    }
    return loss / BATCH;
}

/* Rows k0 … k0 + rows − 1 of grad_w2 = h1ᵀ · grad_z2 (`rows` a compile-time constant after
 * inlining), each element summed over the minibatch's rows in order. */
static inline __attribute__((always_inline)) void gradient_w2_rows(Workspace *ws, float *grad, int k0, const int rows) {
    for (int c0 = 0; c0 < HIDDEN_VECTORS; c0 += COLUMN_BLOCK) {
        vf acc[BLOCK_ROWS][COLUMN_BLOCK];
        for (int r = 0; r < rows; r++)
            for (int c = 0; c < COLUMN_BLOCK; c++) acc[r][c] = splat(0.0f);
        for (int i = 0; i < BATCH; i++) {
            vf d[COLUMN_BLOCK];
            for (int c = 0; c < COLUMN_BLOCK; c++) {
                d[c] = LOAD(ws->grad_z2 + i * HIDDEN + (c0 + c) * NV);
                IN_REGISTER(d[c]);
            }
            for (int r = 0; r < rows; r++) {
                const vf a = splat(ws->hidden1[i * HIDDEN + k0 + r]);
                for (int c = 0; c < COLUMN_BLOCK; c++) acc[r][c] = fma_v(d[c], a, acc[r][c]);
            }
        }
        for (int r = 0; r < rows; r++)
            for (int c = 0; c < COLUMN_BLOCK; c++) STORE(grad + OFF_W2 + (k0 + r) * HIDDEN + (c0 + c) * NV, acc[r][c]);
    }
}

/* The gradient g (N_PARAMETERS, zero in the padding) scaled to global L2 norm at most
 * max_norm, as torch.nn.utils.clip_grad_norm_: by max_norm / (‖g‖ + 1e-6) where that is
 * below 1. The squares are summed in 16 logical lanes, as q_at's products. */
static void clip_gradient(float *g, double max_norm) {
    vf acc[PARTS];
    for (int j = 0; j < PARTS; j++) acc[j] = splat(0.0f);
    for (int v = 0; v < N_PARAMETERS / NV; v++)
        acc[v % PARTS] = fma_v(LOAD(g + v * NV), LOAD(g + v * NV), acc[v % PARTS]);
    const float coefficient = (float)max_norm / (sqrtf(sum_lanes(acc)) + 1e-6f);
    if (coefficient < 1.0f)
        for (int i = 0; i < N_PARAMETERS; i++) g[i] *= coefficient;
}

/* AdamW as torch.optim.AdamW computes it, over one run's flat parameters; `step` is 1-based.
 * Adam's moments of weights whose gradient is zero for a while (the output weights of
 * actions no minibatch took) decay geometrically into the denormal range, where every
 * operation costs ~100 cycles (the step took 17 µs instead of 4.5 on AVX-512). A moment
 * below FLT_MIN (1.2e-38) is therefore stored as 0, in code, so that every CPU does the
 * same; it moves its weight by less than 1e-30. */
static void adamw(float *restrict p, float *restrict m, float *restrict v, const float *restrict g,
                  const Hyperparameters *hp, int64_t step) {
    const double bias_correction1 = 1.0 - power(hp->beta1, step);
    const double bias_correction2 = 1.0 - power(hp->beta2, step);
    const float decay = (float)(1.0 - hp->learning_rate * hp->weight_decay);
    const float step_size = (float)(hp->learning_rate / bias_correction1);
    const float correction2_sqrt = (float)sqrt(bias_correction2);
    const float beta1 = (float)hp->beta1, beta2 = (float)hp->beta2, eps = (float)hp->eps;
    const float grad_coefficient = (float)(1.0 - hp->beta1), square_coefficient = (float)(1.0 - hp->beta2);
    for (int i = 0; i < N_PARAMETERS; i++) {
        p[i] *= decay;
        const float first = m[i] * beta1 + g[i] * grad_coefficient;
        const float second = v[i] * beta2 + g[i] * g[i] * square_coefficient;
        m[i] = fabsf(first) < FLT_MIN ? 0.0f : first;
        v[i] = second < FLT_MIN ? 0.0f : second;
        p[i] -= step_size * m[i] / (sqrtf(v[i]) / correction2_sqrt + eps);
    }
}

/* x^n for n ≥ 0 by squaring, in IEEE double products only: libm's pow may differ in its last
 * bit between C libraries, and the bias corrections feed every step. */
static double power(double x, int64_t n) {
    double result = 1.0;
    for (; n > 0; n >>= 1, x *= x)
        if (n & 1) result *= x;
    return result;
}

/* ---- acting: one network at one state ---- */

static int64_t greedy_action(const float *p, const double state[2]) { return greedy_action_and_value(p, state, 0); }

/* The greedy action of one network at one state; its value max_a Q(s, a) in *value if not NULL. */
static int64_t greedy_action_and_value(const float *p, const double state[2], float *value) {
    float x[2] = {(float)state[0], (float)state[1]};
    float h1[HIDDEN] __attribute__((aligned(64))), h2[HIDDEN] __attribute__((aligned(64))), q[N_ACTIONS];
    input_layer(p, x, 1, h1);
    hidden_layer(h1, p + OFF_W2, p + OFF_B2, 0, 1, h2, 1);
    for (int a = 0; a < N_ACTIONS; a++) q[a] = q_at(p, h2, a);
    const int64_t best = scan_argmax(q);
    if (value) *value = q[best];
    return best;
}

/* The first of equal maxima among q[0 … A − 1], as torch.argmax picks it: the scan that keeps the first
 * strictly greater value (a NaN is never greater, so it wins only at a = 0). */
static int64_t scan_argmax(const float *q) {
    int64_t best = 0;
    for (int a = 1; a < N_ACTIONS; a++) best = q[a] > q[best] ? a : best;
    return best;
}

/* Q(s, a) of network p at one row of its last hidden layer h2 (H): 16 logical lanes, each
 * summing its products in order, then the lanes in order (sum_lanes). */
static inline float q_at(const float *p, const float *h2, int64_t a) {
    vf acc[PARTS];
    for (int j = 0; j < PARTS; j++) acc[j] = splat(0.0f);
    for (int v = 0; v < HIDDEN_VECTORS; v++)
        acc[v % PARTS] = fma_v(LOAD(h2 + v * NV), LOAD(p + OFF_W3 + a * HIDDEN + v * NV), acc[v % PARTS]);
    return sum_lanes(acc) + p[OFF_B3 + a];
}

/* A network's output layer into w3_padded (H, padded A) and b3_padded (padded A), for output_layer. */
static void pad_output_layer(const float *p, float *w3_padded, float *b3_padded) {
    float rows[PADDED_ACTIONS * HIDDEN] __attribute__((aligned(64))); /* w3ᵀ, zero rows for the padding */
    memcpy(rows, p + OFF_W3, N_ACTIONS * HIDDEN * sizeof(float));
    memset(rows + N_ACTIONS * HIDDEN, 0, (PADDED_ACTIONS - N_ACTIONS) * HIDDEN * sizeof(float));
    transpose(rows, HIDDEN, w3_padded, PADDED_ACTIONS, PADDED_ACTIONS, HIDDEN);
    for (int a = 0; a < N_ACTIONS; a++) b3_padded[a] = p[OFF_B3 + a];
    for (int a = N_ACTIONS; a < PADDED_ACTIONS; a++) b3_padded[a] = -INFINITY;
}

/* ---- layers ---- */

/* out = tanh(x · w1 + b1) for n rows: x (n, 2), out (n, H). */
static void input_layer(const float *p, const float *x, int n, float *out) {
    for (int i = 0; i < n; i++) {
        const vf x0 = splat(x[2 * i]), x1 = splat(x[2 * i + 1]);
        for (int v = 0; v < HIDDEN_VECTORS; v++) {
            vf z = fma_v(LOAD(p + OFF_W1 + v * NV), x0, LOAD(p + OFF_B1 + v * NV));
            z = fma_v(LOAD(p + OFF_W1 + HIDDEN + v * NV), x1, z);
            STORE(out + i * HIDDEN + v * NV, tanh_v(z));
        }
    }
}

static void hidden_layer(const float *in, const float *w, const float *bias, const float *derivative_of,
                         int tanh_of, float *out, int64_t n) {
    const int64_t blocked = n - n % BLOCK_ROWS;
    for (int64_t i = 0; i < blocked; i += BLOCK_ROWS)
        hidden_rows(in + i * HIDDEN, w, bias, derivative_of ? derivative_of + i * HIDDEN : 0, tanh_of, out + i * HIDDEN,
                    BLOCK_ROWS);
    const float *rest_derivative = derivative_of ? derivative_of + blocked * HIDDEN : 0;
    switch (n - blocked) {  /* the last rows as one block of a compile-time size */
#define REST(rows) \
    case rows: hidden_rows(in + blocked * HIDDEN, w, bias, rest_derivative, tanh_of, out + blocked * HIDDEN, rows); \
        break;
        REST(1) REST(2) REST(3)
#if BLOCK_ROWS > 4
        REST(4) REST(5)
#endif
#if BLOCK_ROWS > 6
#error "add the remainder cases up to BLOCK_ROWS - 1"
#endif
#undef REST
        default: break;
    }
}

/* `rows` rows (a compile-time constant after inlining) of out = in · w (+ bias), in (·, H),
 * w (H, H), in register blocks of rows × COLUMN_BLOCK vectors. With `tanh_of` set,
 * out = tanh(·); with `derivative_of` set (the layer's activations h), out = · × (1 − h²),
 * the backward step through tanh. Each output element is the bias (or 0) and then one
 * fused multiply-add per k, k in order: the same bits whatever the blocking. */
static inline __attribute__((always_inline)) void hidden_rows(const float *in, const float *w, const float *bias,
                                                              const float *derivative_of, int tanh_of, float *out,
                                                              const int rows) {
    for (int c0 = 0; c0 < HIDDEN_VECTORS; c0 += COLUMN_BLOCK) {
        vf acc[BLOCK_ROWS][COLUMN_BLOCK];
        for (int r = 0; r < rows; r++)
            for (int c = 0; c < COLUMN_BLOCK; c++) acc[r][c] = bias ? LOAD(bias + (c0 + c) * NV) : splat(0.0f);
        for (int k = 0; k < HIDDEN; k++) {
            vf wk[COLUMN_BLOCK];
            for (int c = 0; c < COLUMN_BLOCK; c++) {
                wk[c] = LOAD(w + k * HIDDEN + (c0 + c) * NV);
                IN_REGISTER(wk[c]);
            }
            for (int r = 0; r < rows; r++) {
                const vf a = splat(in[r * HIDDEN + k]);
                for (int c = 0; c < COLUMN_BLOCK; c++) acc[r][c] = fma_v(wk[c], a, acc[r][c]);
            }
        }
        for (int r = 0; r < rows; r++)
            for (int c = 0; c < COLUMN_BLOCK; c++) {
                vf value = acc[r][c];
                if (tanh_of) value = tanh_v(value);
                if (derivative_of) {
                    vf h = LOAD(derivative_of + r * HIDDEN + (c0 + c) * NV);
                    value = fma_v(-(value * h), h, value);
                }
                STORE(out + r * HIDDEN + (c0 + c) * NV, value);
            }
    }
}

static void output_layer(const float *h2, const float *w3_padded, const float *b3_padded, int64_t n,
                         float *max_out, int64_t *argmax_out) {
    const int64_t blocked = n - n % OUTPUT_ROWS;
    for (int64_t i = 0; i < blocked; i += OUTPUT_ROWS)
        output_rows(h2 + i * HIDDEN, w3_padded, b3_padded, max_out ? max_out + i : 0, argmax_out ? argmax_out + i : 0,
                    OUTPUT_ROWS);
    for (int64_t i = blocked; i < n; i++)
        output_rows(h2 + i * HIDDEN, w3_padded, b3_padded, max_out ? max_out + i : 0, argmax_out ? argmax_out + i : 0,
                    1);
}

/* `rows` rows of the output layer from h2 (·, H): max_a Q(s, a) into `max_out`, or the
 * first action attaining it into `argmax_out`. w3 padded (H, padded A) with zero columns and b3
 * padded (AP) with −∞, so the padding never wins. */
static inline __attribute__((always_inline)) void output_rows(const float *h2, const float *w3_padded,
                                                              const float *b3_padded, float *max_out,
                                                              int64_t *argmax_out, const int rows) {
    vf acc[OUTPUT_ROWS][ACTION_VECTORS];
    for (int r = 0; r < rows; r++)
        for (int v = 0; v < ACTION_VECTORS; v++) acc[r][v] = LOAD(b3_padded + v * NV);
    for (int k = 0; k < HIDDEN; k++) {
        vf wk[ACTION_VECTORS];
        for (int v = 0; v < ACTION_VECTORS; v++) {
            wk[v] = LOAD(w3_padded + k * PADDED_ACTIONS + v * NV);
            IN_REGISTER(wk[v]);
        }
        for (int r = 0; r < rows; r++) {
            const vf a = splat(h2[r * HIDDEN + k]);
            for (int v = 0; v < ACTION_VECTORS; v++) acc[r][v] = fma_v(wk[v], a, acc[r][v]);
        }
    }
    for (int r = 0; r < rows; r++) {
        if (argmax_out) {
            argmax_out[r] = first_argmax(acc[r]);
        } else {  /* a maximum is the same in any order (but for the sign of a zero, which no target feels) */
            vf best = acc[r][0];
            for (int v = 1; v < ACTION_VECTORS; v++) best = max_v(best, acc[r][v]);
            float value = best[0];
            for (int l = 1; l < NV; l++) value = best[l] > value ? best[l] : value;
            max_out[r] = value;
        }
    }
}

/* The first action attaining the maximum of one row's Q values (ACTION_VECTORS vectors, the padding −∞):
 * what scan_argmax gives, as torch.argmax does. Without
 * a NaN that is the first lane equal to the maximum, which max_v finds exactly in any order (−0 and +0
 * compare equal, as in the scan); a row holding a NaN is scanned. The scan is a chain of dependent loads
 * and comparisons, and double Q's targets take 128 rows an update. */
static inline int64_t first_argmax(const vf q[ACTION_VECTORS]) {
    vf best = q[0];
    vi unordered = q[0] != q[0];
    for (int v = 1; v < ACTION_VECTORS; v++) {
        best = max_v(best, q[v]);
        unordered |= q[v] != q[v];
    }
    if (__builtin_expect(any_lane(unordered), 0)) {
        /* through memory: indexing q by a variable would spill it */
        float values[PADDED_ACTIONS] __attribute__((aligned(64)));
        for (int v = 0; v < ACTION_VECTORS; v++) STORE(values + v * NV, q[v]);
        return scan_argmax(values);
    }
    const float maximum = max_lanes(best);
    for (int v = 0; v < ACTION_VECTORS; v++) {
        const int equal = equal_lanes(q[v], maximum);
        if (equal) return v * NV + __builtin_ctz((unsigned)equal);
    }
    return 0; /* not reached: some lane holds the maximum */
}

/* ---- elementwise ---- */

/* tanh as Eigen's rational approximation (a 13/6 odd/even minimax fit on the clamped
 * input), its polynomials in fused multiply-adds and one IEEE division; within 3e-7 of
 * torch.tanh (tests/test_native.py). */
static inline vf tanh_v(vf x) {
    const vf clamp = splat(7.90531110763549805f);
    vf y = max_v(min_v(x, clamp), -clamp);
    vf y2 = y * y;
    vf p = fma_v(y2, splat(-2.76076847742355e-16f), splat(2.00018790482477e-13f));
    p = fma_v(y2, p, splat(-8.60467152213735e-11f));
    p = fma_v(y2, p, splat(5.12229709037114e-08f));
    p = fma_v(y2, p, splat(1.48572235717979e-05f));
    p = fma_v(y2, p, splat(6.37261928875436e-04f));
    p = fma_v(y2, p, splat(4.89352455891786e-03f));
    p = y * p;
    vf q = fma_v(y2, splat(1.19825839466702e-06f), splat(1.18534705686654e-04f));
    q = fma_v(y2, q, splat(2.26843463243900e-03f));
    q = fma_v(y2, q, splat(4.89352518554385e-03f));
    vf absolute = (vf)((vi)x & 0x7fffffff);
    return select_v(absolute < 0.0004f, x, p / q);
}

/* The sum of one logical vector's 16 lanes, lane 0 first, from its PARTS vectors. */
static inline float sum_lanes(const vf parts[PARTS]) {
    float s = 0.0f;
    for (int j = 0; j < PARTS; j++)
        for (int l = 0; l < NV; l++) s += parts[j][l];
    return s;
}

/* ---- what this build is: sizes, offsets, work per update, the core's FMA rate ---- */

int64_t dqn_parameter_count(void) { return N_PARAMETERS; }

/* Floats per replay transition (ROW): agent/replay.py's ROW, which bindings.py checks it against. */
int64_t dqn_transition_width(void) { return TRANSITION; }

/* The field offsets of the two structs bindings.py mirrors, which it checks when the library loads: each
 * one's size, then every field's offset in declaration order; hyperparameters (1 + 9) and
 * pendulum (1 + 9) out. */
void dqn_struct_offsets(int64_t hyperparameters[10], int64_t pendulum[10]) {
    const int64_t hp[10] = {sizeof(Hyperparameters), offsetof(Hyperparameters, gamma),
                            offsetof(Hyperparameters, learning_rate), offsetof(Hyperparameters, weight_decay),
                            offsetof(Hyperparameters, beta1), offsetof(Hyperparameters, beta2),
                            offsetof(Hyperparameters, eps), offsetof(Hyperparameters, max_grad_norm),
                            offsetof(Hyperparameters, huber), offsetof(Hyperparameters, double_q)};
    const int64_t pc[10] = {sizeof(PendulumConstants), offsetof(PendulumConstants, max_torque),
                            offsetof(PendulumConstants, torque_step), offsetof(PendulumConstants, friction),
                            offsetof(PendulumConstants, gravity_torque), offsetof(PendulumConstants, inertia),
                            offsetof(PendulumConstants, substep), offsetof(PendulumConstants, upright_angle),
                            offsetof(PendulumConstants, max_speed), offsetof(PendulumConstants, substeps)};
    memcpy(hyperparameters, hp, sizeof hp);
    memcpy(pendulum, pc, sizeof pc);
}

/* What this build is: floats per vector, and whether its fused multiply-adds are the CPU's (1)
 * or libm's fmaf (0, the same bits, slower). */
int64_t dqn_vector_width(void) { return NV; }
int64_t dqn_hardware_fma(void) { return HARDWARE_FMA; }

/* Multiply-adds of one gradient step on a minibatch, biases and activations not counted: per
 * transition, the online forward at the taken action only (2H + H² + H), the target's forward
 * of s' at every action (2H + H² + HA), the backward (the three weight gradients at the taken
 * action, 2H + H² + H, and the two hidden layers' input gradients, H + H²), and with double Q
 * the online forward of s' (2H + H² + HA). A lower bound of the work: the target's forward is
 * counted even where td_targets reuses it. */
int64_t dqn_update_multiply_adds(int64_t double_q) {
    const int64_t taken = 2 * HIDDEN + HIDDEN * HIDDEN + HIDDEN;
    const int64_t every_action = 2 * HIDDEN + HIDDEN * HIDDEN + HIDDEN * N_ACTIONS;
    const int64_t backward = taken + HIDDEN + HIDDEN * HIDDEN;
    return (int64_t)BATCH * (taken + every_action + backward + (double_q ? every_action : 0));
}

/* This core's rate of fused multiply-adds in the kernel's own vectors: `iterations` rounds of 12
 * independent chains, each a named variable kept in a register (an array stays in memory), so
 * that neither their latency nor loads bound it. Returns multiply-adds per second. */
double dqn_fma_rate(int64_t iterations) {
    const vf scale = splat(0.999999f), shift = splat(1e-7f);
    vf c0 = splat(0.0f), c1 = splat(1.0f), c2 = splat(2.0f), c3 = splat(3.0f), c4 = splat(4.0f), c5 = splat(5.0f);
    vf c6 = splat(6.0f), c7 = splat(7.0f), c8 = splat(8.0f), c9 = splat(9.0f), c10 = splat(10.0f), c11 = splat(11.0f);
    struct timespec start, stop;
    clock_gettime(CLOCK_MONOTONIC, &start);
#define CHAIN(c)                      \
    c = fma_v(c, scale, shift); \
    IN_REGISTER(c);
    for (int64_t i = 0; i < iterations; i++) {
        CHAIN(c0) CHAIN(c1) CHAIN(c2) CHAIN(c3) CHAIN(c4) CHAIN(c5)
        CHAIN(c6) CHAIN(c7) CHAIN(c8) CHAIN(c9) CHAIN(c10) CHAIN(c11)
    }
#undef CHAIN
    clock_gettime(CLOCK_MONOTONIC, &stop);
    /* the chains' values are used, so no round is removed */
    volatile float sink = (c0 + c1 + c2 + c3 + c4 + c5 + c6 + c7 + c8 + c9 + c10 + c11)[0];
    (void)sink;
    const double seconds = (double)(stop.tv_sec - start.tv_sec) + 1e-9 * (double)(stop.tv_nsec - start.tv_nsec);
    return (double)iterations * 12 * NV / seconds;
}

/* Offsets of w1, b1, w2, b2, w3, b3 in a run's parameter row. */
void dqn_parameter_offsets(int64_t offsets[6]) {
    const int64_t values[6] = {OFF_W1, OFF_B1, OFF_W2, OFF_B2, OFF_W3, OFF_B3};
    memcpy(offsets, values, sizeof values);
}

/* ---- entry points for the tests: the functions the episode uses, one at a time ---- */

/* The TD loss of one minibatch, rows (B, ROW), and the gradient the optimizer steps with
 * (N_PARAMETERS) out. */
float dqn_loss_and_gradient(const float *online, const float *target, const float *rows, const Hyperparameters *hp,
                            float *gradient) {
    Workspace *ws = this_threads_workspace();
    for (int i = 0; i < BATCH; i++) load_transition(ws, i, rows + i * TRANSITION);
    ws->padded_version = -1;
    const float loss = update_gradient(ws, online, target, hp, 0, 0, -1);
    memcpy(gradient, ws->gradient, sizeof ws->gradient);
    return loss;
}

/* The greedy actions that the output layer picks (first_argmax) for one network (N_PARAMETERS) at n rows
 * of its last hidden layer, h2 (n, H); actions (n) out. */
void dqn_output_argmax(const float *online, int64_t n, const float *h2, int64_t *actions) {
    Workspace *ws = this_threads_workspace();
    pad_output_layer(online, ws->w3_padded, ws->b3_padded);
    ws->padded_version = -1; /* the padding now holds an online network, not a target */
    output_layer(h2, ws->w3_padded, ws->b3_padded, n, 0, actions);
}

/* One AdamW step (1-based `step`) of flat parameters from a gradient, all N_PARAMETERS long. */
void dqn_adamw(float *parameters, float *exp_avg, float *exp_avg_sq, const float *gradient,
               const Hyperparameters *hp, int64_t step) {
    adamw(parameters, exp_avg, exp_avg_sq, gradient, hp, step);
}

/* tanh_v on n floats, n a multiple of 16. */
void dqn_tanh(int64_t n, const float *x, float *out) {
    for (int64_t i = 0; i < n; i += NV) STORE(out + i, tanh_v(LOAD(x + i)));
}
