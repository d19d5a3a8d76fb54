/* pil_precision.h: the controller under test, float32 (-DPIL_F32) or double,
 * and the names of its null stand-ins; shared by harness.c and null_step.c. */
#ifndef PIL_PRECISION_H
#define PIL_PRECISION_H
#ifdef PIL_F32
#include "uuv_dsmc_f32.h"
#include "uuv_dsmc_f32_api.h"
#define P(x) uuv_dsmc_f32_##x
#define NULL_STEP pil_null_step_f32
#define NULL_CTL pil_null_ctl_f32
#else
#include "uuv_dsmc.h"
#include "uuv_dsmc_api.h"
#define P(x) uuv_dsmc_##x
#define NULL_STEP pil_null_step_f64
#define NULL_CTL pil_null_ctl_f64
#endif
#endif /* PIL_PRECISION_H */
