/* difflock/ecu.h: the ECU core of difflock behind a C11 interface.
 *
 * The ECU (tire-force estimator, lock supervisor, LQR/MPC/SMC synchronization controller,
 * actuator monitor) is created from a calibration: the JSON text `difflock calibrate
 * --scenario S --controller C --out cal.json` writes (format: control/calibration_json.hpp
 * of the C++ library). The calibration holds every gain and matrix; nothing is designed at
 * run time. Call difflock_ecu_step once per ECU period (difflock_ecu_period); it advances
 * one tick, does not allocate and cannot fail on finite or non-finite inputs (bad sensor
 * values are handled by the ECU's own supervision and reported in the output).
 *
 *   difflock_ecu* ecu = NULL;
 *   char err[256];
 *   if (difflock_ecu_create(text, text_size, &ecu, err, sizeof err) != DIFFLOCK_OK) {
 *     fprintf(stderr, "%s\n", err);   // e.g. "cal.json: key 'Ts_s': expected ..."
 *   }
 *   difflock_ecu_input in = {0};  ...fill...
 *   difflock_ecu_output out;
 *   difflock_ecu_step(ecu, &in, &out);          // every Ts
 *   difflock_ecu_destroy(ecu);
 *
 * Units are SI; engine torques are at the transmission output in the engaged gear. Wheels
 * are 1 FL, 2 FR, 3 RL, 4 RR of the driven tandem (index 0..3); differentials ia,
 * iw_front, iw_rear (index 0..2). Every function returns a difflock_status; none throws
 * or aborts. One ECU may be used by one thread at a time; distinct ECUs share nothing. */
#ifndef DIFFLOCK_ECU_H
#define DIFFLOCK_ECU_H

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Version of this interface (the structs below); changes only incompatibly. */
#define DIFFLOCK_ECU_API_VERSION 1
#define DIFFLOCK_ECU_WHEELS 4
#define DIFFLOCK_ECU_DIFFERENTIALS 3

typedef enum difflock_status {
  DIFFLOCK_OK = 0,
  DIFFLOCK_BAD_ARGUMENT = 1,    /**< a NULL pointer or a zero-sized buffer where one is needed */
  DIFFLOCK_BAD_CALIBRATION = 2, /**< the calibration text is not valid (message says where) */
  DIFFLOCK_OUT_OF_MEMORY = 3,   /**< creating the ECU could not allocate it */
  DIFFLOCK_INTERNAL_ERROR = 4   /**< anything else (a bug); the message says what */
} difflock_status;

/** Supervisor phase (difflock_ecu_output.phase). */
enum difflock_phase {
  DIFFLOCK_PHASE_INACTIVE = 0, /**< driver owns the engine, brakes released */
  DIFFLOCK_PHASE_SYNC_IA = 1,  /**< synchronizing the inter-axle differential */
  DIFFLOCK_PHASE_SYNC_IW = 2,  /**< IA locked; synchronizing both inter-wheel differentials */
  DIFFLOCK_PHASE_DONE = 3,     /**< all three locked */
  DIFFLOCK_PHASE_ABORTED = 4   /**< timeout or fault (abort_reason) */
};

/** Why a synchronization was aborted (difflock_ecu_output.abort_reason). */
enum difflock_abort_reason {
  DIFFLOCK_ABORT_NONE = 0,
  DIFFLOCK_ABORT_TIMEOUT = 1,
  DIFFLOCK_ABORT_WHEEL_SPEED_FAULT = 2,
  DIFFLOCK_ABORT_SPEED_FAULT = 3,
  DIFFLOCK_ABORT_LOCK_SWITCH_FAULT = 4,
  DIFFLOCK_ABORT_ACTUATOR_FAULT = 5,
  DIFFLOCK_ABORT_CONTROLLER_FAULT = 6,
  DIFFLOCK_ABORT_SPIN_GONE = 7,       /**< not a fault: the spin-out ended, locks not forced;
                                          reported with DIFFLOCK_PHASE_INACTIVE (re-armed) until
                                          the next activation */
  DIFFLOCK_ABORT_NOT_SYNCHRONIZED = 8 /**< the difference never held the window */
};

/** Outcome of the controller's step (difflock_ecu_diagnostics.controller_status). */
enum difflock_controller_status {
  DIFFLOCK_CONTROLLER_IDLE = 0,
  DIFFLOCK_CONTROLLER_OK = 1,
  DIFFLOCK_CONTROLLER_SATURATED = 2,
  DIFFLOCK_CONTROLLER_QP_MAX_ITERATIONS = 3,
  DIFFLOCK_CONTROLLER_QP_FAILED = 4,
  DIFFLOCK_CONTROLLER_BAD_INPUT = 5
};

/** Measurements of one tick. */
typedef struct difflock_ecu_input {
  double t_s;                                    /**< time of the sample, s */
  double wheel_speed_radps[DIFFLOCK_ECU_WHEELS]; /**< measured; NaN on a sensor fault */
  double speed_mps;                              /**< vehicle speed (steer-axle sensors) */
  bool lock_engaged[DIFFLOCK_ECU_DIFFERENTIALS]; /**< lock-engaged switches */
  double grade_rad;                              /**< road grade, positive uphill */
  double driver_engine_request_Nm;               /**< driver's torque request */
  double engine_max_torque_Nm;                   /**< engine's available torque now */
  double engine_torque_Nm;                       /**< delivered engine torque */
  double engine_speed_rpm; /**< crank speed (CAN); NaN if unknown: the monitor then ignores it */
} difflock_ecu_input;

/** Commands of one tick. */
typedef struct difflock_ecu_output {
  bool engine_override;                         /**< the ECU, not the driver, sets T_e */
  double engine_request_Nm;                     /**< >= 0 */
  double brake_request_Nm[DIFFLOCK_ECU_WHEELS]; /**< per wheel end, >= 0 */
  bool lock_request[DIFFLOCK_ECU_DIFFERENTIALS];
  int phase;        /**< enum difflock_phase */
  int abort_reason; /**< enum difflock_abort_reason */
} difflock_ecu_output;

/** What the ECU knew and decided at the last tick, for logging. Transformed quantities
 *  use [avg, ia, iw_front, iw_rear]; input arrays [u_e, u_b1..u_b4]. */
typedef struct difflock_ecu_diagnostics {
  double est_omega_radps[4]; /**< estimated transformed wheel speeds */
  double est_force_N[4];     /**< estimated transformed tire forces */
  double est_speed_mps;
  double est_accel_mps2;
  double ref_omega_radps[4]; /**< references (0 where not controlled) */
  double ref_avg_rate_radps2;
  double u_min[5]; /**< limits given to the controller */
  double u_max[5];
  double u_request[5];   /**< the controller's answer (0 when idle) */
  int controller_status; /**< enum difflock_controller_status */
  int qp_iterations;
  bool estimate_held;   /**< the estimator skipped a non-finite sample */
  bool ia_locked_model; /**< the IA-locked model is in use */
  double t_active_s;    /**< time since activation */
  double act_engine_residual_Nm;
  double act_brake_residual_Nm;
} difflock_ecu_diagnostics;

typedef struct difflock_ecu difflock_ecu; /**< opaque */

/** Creates an ECU from `size` bytes of calibration JSON (need not be NUL-terminated).
 *  On success *ecu is the new ECU (in its power-on state) and DIFFLOCK_OK is returned; on
 *  failure *ecu is NULL and, when `error` is not NULL and error_size > 0, one line naming
 *  the problem (and the key) is written there, NUL-terminated and cut to fit. */
difflock_status difflock_ecu_create(const char* calibration, size_t size, difflock_ecu** ecu,
                                    char* error, size_t error_size);

/** One ECU period: measurements in, commands out (no allocation). */
difflock_status difflock_ecu_step(difflock_ecu* ecu, const difflock_ecu_input* in,
                                  difflock_ecu_output* out);

/** The diagnostics of the last step (zero before the first one). */
difflock_status difflock_ecu_diagnostics_get(const difflock_ecu* ecu,
                                             difflock_ecu_diagnostics* diagnostics);

/** Back to the power-on state (estimator uninitialized, supervisor inactive). */
difflock_status difflock_ecu_reset(difflock_ecu* ecu);

/** The ECU period Ts of the calibration, s: call difflock_ecu_step every Ts. */
difflock_status difflock_ecu_period(const difflock_ecu* ecu, double* Ts_s);

/** Frees the ECU; NULL is accepted (DIFFLOCK_OK). */
difflock_status difflock_ecu_destroy(difflock_ecu* ecu);

/** A static, NUL-terminated name of `status` ("ok", "bad_argument", ...). */
const char* difflock_status_name(difflock_status status);

#ifdef __cplusplus
}
#endif

#endif /* DIFFLOCK_ECU_H */
