/* Scalar type of the shared UWB scheme code.
 * The simulator builds with double; the Crazyflie (Cortex-M4F, single-precision
 * FPU only) defines UWB_REAL_IS_FLOAT so nothing falls back to soft doubles. */
#ifndef UWB_REAL_H
#define UWB_REAL_H

#ifdef UWB_REAL_IS_FLOAT
typedef float uwb_real;
#else
typedef double uwb_real;
#endif

#endif /* UWB_REAL_H */
