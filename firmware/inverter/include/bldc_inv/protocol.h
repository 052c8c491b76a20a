#ifndef BLDC_INV_PROTOCOL_H
#define BLDC_INV_PROTOCOL_H
/* The drive <-> inverter CAN FD protocol (docs/inverter_protocol.md, drivers/can/
 * bldc_inverter.dbc): the one definition of its constants, and the inverter's codec. Pure
 * functions: no I/O, no heap, no libm; single-precision floats only (a Cortex-M4F's FPU).
 *
 * 11-bit IDs = base + node_id (0..15). Little-endian fields. Every frame starts with the E2E
 * header: bytes 0-1 CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF) over the data ID (low byte,
 * high byte; not sent) and bytes 2..len-1; byte 2 the alive counter. Data ID = 0xB000 | CAN ID.
 *
 *   Fault     0x080+n  8 B  counter, reserved, fault_bits u32
 *   Command   0x100+n 16 B  counter, flags (b0 enable, b1 sync request), mode u8, reserved,
 *                           u_V[3] i16 x 0.01 V, basis_time u32 us
 *   Feedback  0x180+n 32 B  counter, flags (b0 bridge on), i_A[3] i16 x 0.01 A,
 *                           theta u16 x 2pi/65536 rad, omega i32 x 0.001 rad/s, bus u16 x 0.01 V,
 *                           u_V[3] i16 x 0.01 V, status u32, sample_time u32 us
 *   Heartbeat 0x700+n  8 B  counter, state u8, uptime u32 ms, reserved
 *
 * Cost (Cortex-M4F, -Os; docs/inverter_firmware.md has the measured numbers): each call is
 * bounded by the frame length, no loops over anything else; any context may call these (they
 * touch only their arguments). */

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define BLDC_INV_MAX_NODE_ID 15u
#define BLDC_INV_FAULT_BASE_ID 0x080u
#define BLDC_INV_COMMAND_BASE_ID 0x100u
#define BLDC_INV_FEEDBACK_BASE_ID 0x180u
#define BLDC_INV_HEARTBEAT_BASE_ID 0x700u
#define BLDC_INV_FAULT_BYTES 8u
#define BLDC_INV_COMMAND_BYTES 16u
#define BLDC_INV_FEEDBACK_BYTES 32u
#define BLDC_INV_HEARTBEAT_BYTES 8u
#define BLDC_INV_FRAME_MAX_BYTES 64u
#define BLDC_INV_E2E_DATA_ID_PREFIX 0xB000u

/* Field scales (the DBC factors): raw x scale = value. */
#define BLDC_INV_VOLT_SCALE_V 0.01f
#define BLDC_INV_CURRENT_SCALE_A 0.01f
#define BLDC_INV_OMEGA_SCALE_RAD_S 0.001f
#define BLDC_INV_THETA_COUNTS_PER_TURN 65536.0f /* theta raw x 2pi/65536 = rad */

/* Command flags (byte 3). */
#define BLDC_INV_FLAG_ENABLE 0x01u
/* "Answer with a Feedback of your newest sample; this frame is no set-point": the drive's
 * start-up probe. It starts a new E2E session and does not arm the watchdog. */
#define BLDC_INV_FLAG_SYNC_REQUEST 0x02u
/* Feedback flags (byte 3). */
#define BLDC_INV_FLAG_BRIDGE_ON 0x01u

/* Status / fault bits of the Feedback and the Fault frame (0 = healthy). */
#define BLDC_INV_STATUS_WATCHDOG 0x01u      /* no set-point in time: bridge open */
#define BLDC_INV_STATUS_HW_FAULT 0x02u      /* the power stage itself failed (emulator: plant) */
#define BLDC_INV_STATUS_BAD_COMMAND 0x04u   /* unusable set-point: zero held */
#define BLDC_INV_STATUS_OVER_CURRENT 0x08u  /* |i_k| over the trip: bridge open, latched */
#define BLDC_INV_STATUS_FAULT_MASK 0x0Fu

/* The drive's mode in each Command (core::DriveState's numbers). */
#define BLDC_INV_MODE_IDLE 0u
#define BLDC_INV_MODE_IDENTIFY 1u
#define BLDC_INV_MODE_CONTROL 2u
#define BLDC_INV_MODE_FAULT 3u
#define BLDC_INV_MODE_MAX 3u

/* Heartbeat state: the inverter's state machine. */
typedef enum {
  BLDC_INV_STATE_INIT = 0,
  BLDC_INV_STATE_READY = 1,   /* healthy, bridge open */
  BLDC_INV_STATE_RUNNING = 2, /* healthy, bridge closed on a set-point */
  BLDC_INV_STATE_FAULT = 3    /* a status bit is set */
} bldc_inv_state;

typedef enum {
  BLDC_INV_MSG_FAULT = 0,
  BLDC_INV_MSG_COMMAND = 1,
  BLDC_INV_MSG_FEEDBACK = 2,
  BLDC_INV_MSG_HEARTBEAT = 3
} bldc_inv_message;

/* Codec results. Bands: 0 ok; 1x bad input to an encoder; 2x a frame rejected by a decoder. */
typedef enum {
  BLDC_INV_CODEC_OK = 0,
  BLDC_INV_CODEC_BAD_NODE_ID = 10,  /* node_id above BLDC_INV_MAX_NODE_ID */
  BLDC_INV_CODEC_OUT_OF_RANGE = 11, /* a value is non-finite or does not fit its field */
  BLDC_INV_CODEC_WRONG_ID = 20,     /* another message or node, extended ID, or not FD */
  BLDC_INV_CODEC_BAD_LENGTH = 21,   /* len is not the message's size */
  BLDC_INV_CODEC_CRC_ERROR = 22,    /* E2E CRC mismatch */
  BLDC_INV_CODEC_BAD_FIELD = 23     /* reserved bits set or an enumerated field out of range */
} bldc_inv_codec_status;

/* One CAN FD data frame as the port hands it over (error and remote frames never reach the
 * library). Encoders write id, extended (false), fd and brs (true), len and data[0..len). */
typedef struct {
  uint32_t id;
  bool extended;
  bool fd;
  bool brs;
  uint8_t len;
  uint8_t data[BLDC_INV_FRAME_MAX_BYTES];
} bldc_inv_frame;

/* Drive -> inverter, one per control period. */
typedef struct {
  uint8_t alive_counter;
  bool enable;
  bool sync_request;
  uint8_t mode;             /* BLDC_INV_MODE_* */
  int16_t u_raw[3];         /* phase voltages, raw x BLDC_INV_VOLT_SCALE_V = V */
  uint32_t basis_time_us;   /* sample_time_us of the Feedback it was computed from */
} bldc_inv_command;

/* Inverter -> drive, one per control period, sampled at sample_time_us. */
typedef struct {
  uint8_t alive_counter;
  bool bridge_on;
  float i_A[3];        /* phase currents [A], |i| <= 327.67 */
  float theta_rad;     /* electrical angle [rad]; wrapped to [0, 2pi) by the encoder */
  float omega_rad_s;   /* electrical speed [rad/s] */
  float bus_V;         /* DC bus voltage [V], 0..655.35 */
  float u_V[3];        /* voltage applied over the period ending at the sample [V] */
  uint32_t status;     /* BLDC_INV_STATUS_* */
  uint32_t sample_time_us;
} bldc_inv_feedback;

typedef struct {
  uint8_t alive_counter;
  uint8_t state; /* bldc_inv_state */
  uint32_t uptime_ms;
} bldc_inv_heartbeat;

typedef struct {
  uint8_t alive_counter;
  uint32_t fault_bits;
} bldc_inv_fault;

/* CAN ID of a message for a node; 0 when node_id is out of range. */
uint32_t bldc_inv_can_id(bldc_inv_message m, uint8_t node_id);
/* E2E data ID (0xB000 | CAN ID). */
uint16_t bldc_inv_data_id(bldc_inv_message m, uint8_t node_id);
/* CRC-16/CCITT-FALSE over the data ID (low byte, high byte) and then bytes[0..n). */
uint16_t bldc_inv_crc16(uint16_t data_id, const uint8_t* bytes, uint32_t n);

/* Encoders: out is written only on BLDC_INV_CODEC_OK. */
bldc_inv_codec_status bldc_inv_encode_command(const bldc_inv_command* m, uint8_t node_id,
                                              bldc_inv_frame* out);
bldc_inv_codec_status bldc_inv_encode_feedback(const bldc_inv_feedback* m, uint8_t node_id,
                                               bldc_inv_frame* out);
bldc_inv_codec_status bldc_inv_encode_heartbeat(const bldc_inv_heartbeat* m, uint8_t node_id,
                                                bldc_inv_frame* out);
bldc_inv_codec_status bldc_inv_encode_fault(const bldc_inv_fault* m, uint8_t node_id,
                                            bldc_inv_frame* out);

/* Decodes a Command: checks node, ID, FD, length, the E2E CRC with the data ID expected for
 * node_id, then the fields. out is written only on BLDC_INV_CODEC_OK. The counter check is the
 * E2E receiver's (bldc_inv/e2e.h). */
bldc_inv_codec_status bldc_inv_decode_command(const bldc_inv_frame* f, uint8_t node_id,
                                              bldc_inv_command* out);

#ifdef __cplusplus
}
#endif
#endif /* BLDC_INV_PROTOCOL_H */
