/* lockstep_api.h — extern "C" surface of the compiled lockstep stepper (lockstep.cpp):
 * whole spans of SITL steps in one call. Each 1 ms step does what
 * aerohook.sim.sitl.Sitl's Python step does: truth -> IMU, magnetometer and barometer
 * register models (seeded noise from the caller's buffer), the camera's
 * VISION_POSITION_ESTIMATE and the ground station's HEARTBEAT into the firmware links,
 * the FlightApp passes on the sim HAL, the XH430 chain exchange, the link bytes out,
 * the ESC decoders, the servo currents and the world step (shared_c ah_world_step).
 * The outgoing link bytes and per-step samples go into the caller's arrays; Python
 * handles the edges between spans. aerohook.sim.sitl reads this header itself
 * (aerohook.fwlib.header_cdef): keep it plain C. */
#pragma once

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* What stays fixed over a span (SitlConfig). */
typedef struct {
    uint32_t dt_us;
    uint32_t camera_period_us;     /* 0: no camera frames */
    uint32_t heartbeat_period_us;  /* 0: no ground-station heartbeats */
    int32_t state_source_truth;    /* 1: the controller flies on the truth (ah_app_set_external_state) */
    int32_t imu_frozen;            /* bits 1 LSM6DSOX, 2 MPU6050: those IMU models keep their last sample */
    int32_t hard_iron_on;          /* 1: mag_hard_iron is added to the field */
    uint8_t camera_sysid, camera_compid, gcs_sysid, gcs_compid;
    double accel_sigma, gyro_sigma, camera_pos_sigma, camera_att_sigma; /* per sample */
    double battery_v;
    double accel_bias[3], gyro_bias[3], mag_hard_iron[3]; /* FLU, SI */
    double mag_W[3];               /* the Earth field in {W} [T] */
    int32_t dxl_silent;            /* 1: the XH430s stop replying (what the firmware sends is dropped) */
    int32_t stop_on_text;          /* 1: the span ends after a step whose USB bytes may hold a STATUSTEXT */
    uint32_t camera_latency_us;    /* frames reach the link this long after their exposure (stamped with it) */
    const void *cam_model;         /* NULL, or an ah_cam_model_t * (shared_c): frames go through the marker
                                      camera model, with its drops and flips, instead of the plain noise */
    void *cam_rng;                 /* the ah_rng_t * that model draws from (kept from span to span) */
    /* tx_keep_n > 0: of the USB link only the MAVLink 2 frames with these message ids come back
     * (a byte that starts no frame, or a frame cut at a step's end, lets everything through from
     * there on), of the other links nothing: for a reader that decodes only those */
    uint32_t tx_keep_ids[8];
    int32_t tx_keep_n;
    /* the companion's pallet camera (pallet_period_us > 0; aerohook.sim.perturb.PalletCamera):
     * LANDING_TARGET of the pallet on the companion link at that period while the pallet's
     * marker plane (pallet_marker_dz above its origin) is in the down-looking camera's view
     * (|x/-z| < tan_half_x, |y/-z| < tan_half_y, farther than min_range) and not carried, its
     * position noise sigma_per_m times the range, delivered pallet_latency_us after the
     * exposure and stamped with it, before the step's other links */
    uint32_t pallet_period_us, pallet_latency_us;
    double pallet_tan_half_x, pallet_tan_half_y, pallet_min_range, pallet_marker_dz;
    double pallet_sigma_per_m, pallet_yaw_sigma;
} ah_lockstep_config_t;

/* What moves from span to span (both ways). */
typedef struct {
    uint64_t t_us, next_cam_us, next_hb_us, steps;
    uint32_t camera_sent;
    uint32_t camera_seq, gcs_seq;  /* the senders' MAVLink sequence numbers (pymavlink's pack() keeps
                                      them: only its send() advances them) */
    double throttle[4];            /* [%] the ESCs drove the motors with in the last step */
    double joint_current[2];       /* [A] the servos' current command in the last step */
    uint32_t camera_dropped, camera_flipped; /* frames the camera model lost / flipped */
    uint32_t late_head, late_n;    /* the frames camera_latency_us still holds, in span->late */
    int32_t tx_unfiltered;         /* 1: tx_keep_ids met bytes it could not walk; all of USB passes */
    uint64_t pallet_next_us;       /* the pallet camera's next exposure */
    uint32_t pallet_sent;          /* LANDING_TARGET frames delivered */
    uint32_t pallet_head, pallet_n; /* the frames its latency still holds, in span->pallet_late */
} ah_lockstep_state_t;

/* A camera frame held back by the latency. */
typedef struct {
    uint64_t due_us;               /* delivered by the first step starting at or after this */
    uint32_t len;
    uint8_t data[280];             /* the packed frame (MAVLINK_MAX_PACKET_LEN) */
} ah_lockstep_late_t;

/* A scenario event applied before the chips of the step that starts with st->steps == step. */
enum { AH_LOCKSTEP_SETPOINT = 1, AH_LOCKSTEP_JOINT_TARGET = 2 };
typedef struct {
    uint64_t step;
    int32_t kind;
    double v[4];                   /* setpoint: x, y, z, yaw; joint target: theta1, theta2 */
} ah_lockstep_event_t;

/* One step's sample, taken after its world step. */
typedef struct {
    double xi[9], nu[8];           /* the truth */
    double est_xi[9];              /* the firmware's state estimate */
    double q_des[4], joint_ref[2];
    int32_t armed, failsafe, fs_action;
    int32_t contact;               /* the hook or a foot touches the ground */
    int32_t pallet_contact;        /* ah_world_truth_t.pallet_contact (the resting pallet's body touched) */
    int32_t pallet_carried;
    double pallet_z;               /* the pallet's bottom height [m] */
} ah_lockstep_sample_t;

/* A run of bytes a firmware link sent in one step. */
typedef struct {
    uint64_t t_us;                 /* the step's start */
    int32_t link;
    uint32_t offset, len;          /* in tx */
} ah_lockstep_chunk_t;

enum {
    AH_LOCKSTEP_OK = 0,
    AH_LOCKSTEP_ENOISE = 1,        /* the noise buffer ran out (refill and go on) */
    AH_LOCKSTEP_EFULL = 2,         /* the tx or chunk arrays are full (drain and go on) */
    AH_LOCKSTEP_ECHIPS = -1,       /* a chip truth was not finite */
    AH_LOCKSTEP_EDXL = -2,         /* the XH430 exchange refused */
    AH_LOCKSTEP_EWORLD = -3,       /* the world step failed (status in world_status) */
    AH_LOCKSTEP_ELINK = -4,        /* a link's receive buffer was full */
    AH_LOCKSTEP_EARG = -5,
    AH_LOCKSTEP_ELATE = -6         /* more frames held back than span->late holds */
};

typedef struct {
    void *world;                   /* ah_world_t * (shared_c) */
    void *truth;                   /* ah_world_truth_t *: the current truth in, the last one out */
    void *world_cache;             /* NULL or an ah_world_cache_t * kept from span to span (shared_c) */
    const double *noise;           /* standard normals, consumed from noise_i on */
    size_t noise_n, noise_i;
    const ah_lockstep_event_t *events; /* sorted by step */
    size_t n_events;
    ah_lockstep_sample_t *samples; /* NULL or one per step */
    uint8_t *tx;                   /* the bytes the links sent */
    size_t tx_cap, tx_n;
    ah_lockstep_chunk_t *chunks;
    size_t chunk_cap, chunk_n;
    int32_t error;                 /* AH_LOCKSTEP_* of the step that stopped the span */
    int32_t world_status;
    ah_lockstep_late_t *late;      /* ring of late_cap held frames (camera_latency_us > 0) */
    uint32_t late_cap;
    int32_t stopped;               /* 1: the span ended early for stop_on_text */
    /* timing != 0: wall time per phase added to phase_ns (AH_LOCKSTEP_PHASE_*), for the bench */
    int32_t timing;
    double phase_ns[9];
    const double *pallet_noise;    /* the pallet camera's standard normals (4 per frame seen), from _i on */
    size_t pallet_noise_n, pallet_noise_i;
    ah_lockstep_late_t *pallet_late; /* ring of pallet_late_cap held LANDING_TARGET frames */
    uint32_t pallet_late_cap;
} ah_lockstep_span_t;

/* the phases of a step, as timed */
enum {
    AH_LOCKSTEP_PHASE_CHIPS = 0,      /* truth -> IMU / magnetometer / barometer models (noise included) */
    AH_LOCKSTEP_PHASE_LINKS_IN = 1,   /* camera frame and heartbeat packed and fed */
    AH_LOCKSTEP_PHASE_FIRMWARE = 2,   /* the FlightApp passes (the I2C register models they read excluded) */
    AH_LOCKSTEP_PHASE_I2C_MODELS = 3, /* the register models answering the firmware's I2C transfers */
    AH_LOCKSTEP_PHASE_SERVOS = 4,     /* the XH430 chain exchange */
    AH_LOCKSTEP_PHASE_LINKS_OUT = 5,  /* the link bytes taken out */
    AH_LOCKSTEP_PHASE_ESC = 6,        /* ESC decoders and servo currents */
    AH_LOCKSTEP_PHASE_WORLD = 7,      /* ah_world_step */
    AH_LOCKSTEP_PHASE_SAMPLE = 8      /* the per-step sample (diag) */
};

/* The LANDING_TARGET the pallet camera packs at time t_us from this truth (an
 * ah_world_truth_t *) and 4 standard normals: its length in out (MAVLINK_MAX_PACKET_LEN
 * bytes), 0 when the pallet is not in view or carried; the range in *range_m. What a span
 * sends, for tests against the Python model. */
uint32_t ah_lockstep_pallet_frame(const ah_lockstep_config_t *cfg, const void *truth, uint64_t t_us,
                                  uint32_t seq, const double noise[4], uint8_t *out, double *range_m);

/* Up to `steps` steps of instance h (selected for the span); returns the steps done.
 * Fewer when span->error says why (the state is that after the last step done). */
uint32_t ah_lockstep_run(struct ah_sim_instance *h, const ah_lockstep_config_t *cfg, ah_lockstep_state_t *st,
                         ah_lockstep_span_t *span, uint32_t steps);

#ifdef __cplusplus
}
#endif
