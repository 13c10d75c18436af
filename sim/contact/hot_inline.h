// The per-contact hot path is inlined into the engine's pair loop (a call per
// contact costs as much as the formulas, and a call inside a SIMD loop stops
// it from vectorising).
#pragma once

#if defined(__GNUC__)
#define POWDERFLOW_HOT_INLINE inline __attribute__((always_inline))
#else
#define POWDERFLOW_HOT_INLINE inline
#endif
