/* The CPU kernel's SIMD layer: the target's vectors and the operations dqn.c builds on.
 *
 * One block per target picks the vector width and register blocking (an emulated width for the
 * tests, AVX-512, AVX2 + FMA, NEON, and SSE2 without FMA); then, per target, the operations:
 * fma_v (a·b + c rounded once), splat (a broadcast), select_v, min_v and max_v (lane by lane),
 * max_lanes, equal_lanes and any_lane (across a vector's lanes), and transpose (NV × NV tiles in registers), with LOAD, STORE and IN_REGISTER. Every target computes
 * the same bits with them (dqn.c says how); this file holds everything that differs by target.
 */
#ifndef DQN_SIMD_H
#define DQN_SIMD_H

#include <math.h>
#include <stdint.h>

/* ---- the target's vectors ---- */

#if defined(DQN_EMULATE_WIDTH)
/* tests/test_cpu_targets.py only: the blocks, transposes and logical lanes of the 16- or 8-float
 * targets in generic vectors with libm's fmaf, so that their bits are checked on any CPU */
#define NV DQN_EMULATE_WIDTH
#define ACCUMULATORS (NV == 16 ? 16 : 12)
#define COLUMN_BLOCK (NV == 16 ? 4 : 2)
#define REGISTERS (NV == 16 ? 32 : 16)
#define HARDWARE_FMA 0
#define VECTOR_BYTES (4 * NV)
#define GENERIC_VECTORS 1
#elif defined(__AVX512F__)
#include <immintrin.h>
#define NV 16
#define ACCUMULATORS 16 /* of 32 registers: 4 rows × 4 vectors, beside a k's weights and a broadcast */
#define COLUMN_BLOCK 4
#define REGISTERS 32
#define HARDWARE_FMA 1
#define VECTOR_BYTES 64
#define AVX512_VECTORS 1
#elif defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define NV 8
#define ACCUMULATORS 12 /* of 16 registers: 6 rows × 2 vectors (faster than 3 × 4 or 2 × 4 in one noisy comparison) */
#define COLUMN_BLOCK 2
#define REGISTERS 16
#define HARDWARE_FMA 1
#define VECTOR_BYTES 32
#define AVX2_VECTORS 1
#elif defined(__aarch64__) && defined(__ARM_NEON)
#include <arm_neon.h>
#define NV 4
#define ACCUMULATORS 16 /* of 32 registers: 4 rows × 4 vectors */
#define COLUMN_BLOCK 4
#define REGISTERS 32
#define HARDWARE_FMA 1
#define VECTOR_BYTES 16
#define NEON_VECTORS 1
#elif defined(__SSE2__)
#define NV 4
#define ACCUMULATORS 12 /* of 16 registers: 6 rows × 2 vectors, as AVX2 */
#define COLUMN_BLOCK 2
#define REGISTERS 16
#define HARDWARE_FMA 0
#define VECTOR_BYTES 16
#define GENERIC_VECTORS 1
#else
#error "the CPU kernel knows x86-64 (SSE2, AVX2 + FMA, AVX-512) and aarch64 (NEON); train with engine='torch'"
#endif

/* A vector wider than the target's registers would be split by the compiler, operation by
 * operation (and, with -Wall -Werror, its ABI warning stops the build): refuse it here. */
#if NV * 4 != VECTOR_BYTES
#error "NV does not match the target's vector registers"
#endif

typedef float vf __attribute__((vector_size(VECTOR_BYTES)));
typedef float vfu __attribute__((vector_size(VECTOR_BYTES), aligned(4))); /* memory of unknown alignment */
typedef int32_t vi __attribute__((vector_size(VECTOR_BYTES)));

#define LOAD(p) (*(const vfu *)(p))
#define STORE(p, v) (*(vfu *)(p) = (v))

/* ---- the operations, one block per target ---- */

/* IN_REGISTER keeps a loaded vector in a register: without it the compiler folds the load into
 * each of the fused multiply-adds that use it, and a block of them becomes bound by its loads.
 * select_v (mask ? yes : no), min_v (a < b ? a : b) and max_v (a > b ? a : b): x86's blend, min and
 * max instructions compute exactly these (the second operand where the comparison fails, NaN and
 * ±0 included); elsewhere the same in bitwise operations. */
#if defined(AVX512_VECTORS)
#define IN_REGISTER(v) __asm__("" : "+x"(v))
static inline vf fma_v(vf a, vf b, vf c) { return (vf)_mm512_fmadd_ps((__m512)a, (__m512)b, (__m512)c); }
static inline vf splat(float x) { return (vf)_mm512_set1_ps(x); }
static inline vf select_v(vi mask, vf yes, vf no) {
    return (vf)_mm512_mask_blend_ps(_mm512_movepi32_mask((__m512i)mask), (__m512)no, (__m512)yes);
}
static inline vf min_v(vf a, vf b) { return (vf)_mm512_min_ps((__m512)a, (__m512)b); }
static inline vf max_v(vf a, vf b) { return (vf)_mm512_max_ps((__m512)a, (__m512)b); }
static inline float max_lanes(vf v) { return _mm512_reduce_max_ps((__m512)v); }
static inline int equal_lanes(vf v, float x) { return (int)_mm512_cmpeq_ps_mask((__m512)v, _mm512_set1_ps(x)); }
static inline int any_lane(vi mask) { return _mm512_movepi32_mask((__m512i)mask) != 0; }
#elif defined(AVX2_VECTORS)
#define IN_REGISTER(v) __asm__("" : "+x"(v))
static inline vf fma_v(vf a, vf b, vf c) { return (vf)_mm256_fmadd_ps((__m256)a, (__m256)b, (__m256)c); }
static inline vf splat(float x) { return (vf)_mm256_set1_ps(x); }
static inline vf select_v(vi mask, vf yes, vf no) {
    return (vf)_mm256_blendv_ps((__m256)no, (__m256)yes, (__m256)mask);
}
static inline vf min_v(vf a, vf b) { return (vf)_mm256_min_ps((__m256)a, (__m256)b); }
static inline vf max_v(vf a, vf b) { return (vf)_mm256_max_ps((__m256)a, (__m256)b); }
static inline float max_lanes(vf v) {
    __m128 m = _mm_max_ps(_mm256_castps256_ps128((__m256)v), _mm256_extractf128_ps((__m256)v, 1));
    m = _mm_max_ps(m, _mm_movehl_ps(m, m));
    return _mm_cvtss_f32(_mm_max_ss(m, _mm_shuffle_ps(m, m, 1)));
}
static inline int equal_lanes(vf v, float x) {
    return _mm256_movemask_ps(_mm256_cmp_ps((__m256)v, _mm256_set1_ps(x), _CMP_EQ_OQ));
}
static inline int any_lane(vi mask) { return _mm256_movemask_ps((__m256)mask) != 0; }
#elif defined(NEON_VECTORS)
#define IN_REGISTER(v) __asm__("" : "+w"(v))
static inline vf fma_v(vf a, vf b, vf c) { return (vf)vfmaq_f32((float32x4_t)c, (float32x4_t)a, (float32x4_t)b); }
static inline vf splat(float x) { return (vf)vdupq_n_f32(x); }
static inline vf select_v(vi mask, vf yes, vf no) { return (vf)(((vi)yes & mask) | ((vi)no & ~mask)); }
static inline vf min_v(vf a, vf b) { return select_v(a < b, a, b); }
static inline vf max_v(vf a, vf b) { return select_v(a > b, a, b); }
#else /* SSE2 without FMA, and the emulated widths: libm's correctly rounded fmaf, lane by lane */
#define IN_REGISTER(v) ((void)0)
static inline vf fma_v(vf a, vf b, vf c) {
    vf out;
    for (int l = 0; l < NV; l++) out[l] = fmaf(a[l], b[l], c[l]);
    return out;
}
static inline vf splat(float x) {
    vf v;
    for (int l = 0; l < NV; l++) v[l] = x;
    return v;
}
static inline vf select_v(vi mask, vf yes, vf no) { return (vf)(((vi)yes & mask) | ((vi)no & ~mask)); }
static inline vf min_v(vf a, vf b) { return select_v(a < b, a, b); }
static inline vf max_v(vf a, vf b) { return select_v(a > b, a, b); }
#endif

/* Across one vector's lanes: max_lanes (the largest; every order gives the same value, NaN aside),
 * equal_lanes (bit l set where lane l equals x) and any_lane (whether a mask has a lane set). x86
 * has them in a few instructions (above); elsewhere, lane by lane. */
#if !defined(AVX512_VECTORS) && !defined(AVX2_VECTORS)
static inline float max_lanes(vf v) {
    float m = v[0];
    for (int l = 1; l < NV; l++) m = v[l] > m ? v[l] : m;
    return m;
}
static inline int equal_lanes(vf v, float x) {
    int bits = 0;
    for (int l = 0; l < NV; l++) bits |= (v[l] == x) << l;
    return bits;
}
static inline int any_lane(vi mask) {
    int any = 0;
    for (int l = 0; l < NV; l++) any |= mask[l] != 0;
    return any;
}
#endif

/* out (columns × rows, row stride out_stride) = inᵀ for in (rows × columns, row stride
 * in_stride), both counts multiples of NV: NV × NV tiles, each transposed in registers by
 * log2(NV) rounds of swapping its off-diagonal blocks (NV/2 × NV/2, …, 1 × 1). A scalar
 * loop stores one float per cycle, and took 1.9 µs of each update for w2 on AVX-512. */
#define SWAP_LO(i, d) (((i) & (d)) ? NV + (i) - (d) : (i))  /* lane i of the lower row after the swap */
#define SWAP_HI(i, d) (((i) & (d)) ? NV + (i) : (i) + (d))  /* and of the upper row */
#if NV == 16
#define EACH_LANE(F, d) F(0, d), F(1, d), F(2, d), F(3, d), F(4, d), F(5, d), F(6, d), F(7, d), F(8, d), \
                        F(9, d), F(10, d), F(11, d), F(12, d), F(13, d), F(14, d), F(15, d)
#elif NV == 8
#define EACH_LANE(F, d) F(0, d), F(1, d), F(2, d), F(3, d), F(4, d), F(5, d), F(6, d), F(7, d)
#else
#define EACH_LANE(F, d) F(0, d), F(1, d), F(2, d), F(3, d)
#endif

/* Lanes of a and b by constant indices (0 … NV−1: a's, NV … 2NV−1: b's): clang's and GCC 12's
 * __builtin_shufflevector, or GCC's older __builtin_shuffle with a mask vector. */
#if defined(__clang__) || __GNUC__ >= 12
#define SHUFFLE(a, b, F, d) __builtin_shufflevector(a, b, EACH_LANE(F, d))
#else
#define SHUFFLE(a, b, F, d) __builtin_shuffle(a, b, (vi){EACH_LANE(F, d)})
#endif

#define SWAP_ROUND(r, d)                                  \
    do {                                                  \
        for (int i = 0; i < NV; i++)                      \
            if (!(i & (d))) {                             \
                vf a = r[i], b = r[i + (d)];              \
                r[i] = SHUFFLE(a, b, SWAP_LO, d);         \
                r[i + (d)] = SHUFFLE(a, b, SWAP_HI, d);   \
            }                                             \
    } while (0)

static void transpose(const float *in, int64_t in_stride, float *out, int64_t out_stride, int rows, int columns) {
    for (int i0 = 0; i0 < rows; i0 += NV)
        for (int j0 = 0; j0 < columns; j0 += NV) {
            vf r[NV];
            for (int i = 0; i < NV; i++) r[i] = LOAD(in + (i0 + i) * in_stride + j0);
#if NV == 16
            SWAP_ROUND(r, 8);
#endif
#if NV >= 8
            SWAP_ROUND(r, 4);
#endif
            SWAP_ROUND(r, 2);
            SWAP_ROUND(r, 1);
            for (int j = 0; j < NV; j++) STORE(out + (j0 + j) * out_stride + i0, r[j]);
        }
}

#endif /* DQN_SIMD_H */
