/* The double-precision peak of one core, for bench/flops.py: CHAINS independent chains of
   fused multiply-adds on vectors of VEC bytes (32 for AVX2, 64 for AVX-512), held in registers.
   Compiled at bench time with gcc -O2 -march=native -ffp-contract=fast. */
#ifndef VEC
#define VEC 32
#endif
#ifndef CHAINS
#define CHAINS 12
#endif
#define LANES (VEC / 8)

typedef double vec __attribute__((vector_size(VEC)));

double fma_chains(long n) {
    vec acc[CHAINS], m, c;
    for (int k = 0; k < LANES; k++) {
        m[k] = 0.9999999;
        c[k] = 1e-9;
    }
    for (int i = 0; i < CHAINS; i++)
        for (int k = 0; k < LANES; k++) acc[i][k] = 1.0 + i;
    for (long t = 0; t < n; t++) {
#pragma GCC unroll 32
        for (int i = 0; i < CHAINS; i++) acc[i] = acc[i] * m + c;
    }
    /* every chain summed into lane 0 and returned, so that none is dead code (as the LLVM kernel) */
    vec sum = acc[0];
    for (int i = 1; i < CHAINS; i++) sum += acc[i];
    return sum[0];
}
