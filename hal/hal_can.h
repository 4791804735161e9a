/*
 * hal_can.h - CAN 2.0B with 29-bit extended identifiers only.
 *
 * Frames received are handed to the application by calling fw_isr_can_rx() from
 * the port's CAN RX interrupt (or, on the host, from the simulation loop), once per
 * frame, in bus order. Frames that do not match a filter are never delivered.
 */
#ifndef HAL_CAN_H
#define HAL_CAN_H

#include <stdint.h>

#include "hal_types.h"

#define HAL_CAN_EXT_ID_MASK 0x1FFFFFFFu

typedef struct hal_can_frame {
    uint32_t id;     /* 29-bit extended identifier */
    uint8_t dlc;     /* 0..8 */
    uint8_t data[8]; /* bytes past dlc are zero on receive and ignored on send */
} hal_can_frame;

typedef struct hal_can_filter {
    uint32_t id;   /* accept when (frame.id & mask) == (id & mask) */
    uint32_t mask; /* 29-bit; 0x1FFFFFFF matches one ID exactly */
} hal_can_filter;

typedef struct hal_can_counters {
    uint32_t tx_error;   /* transmit error counter (TEC) as the controller reports it */
    uint32_t rx_error;   /* receive error counter (REC) */
    uint32_t bus_off;    /* times the controller went bus-off since start */
    uint32_t tx_dropped; /* frames refused because the TX queue was full */
    /* frames lost before fw_isr_can_rx() saw them: the controller's receive FIFO overran
     * (bxCAN FOVR) or, on the host, the kernel dropped them on the socket (SO_RXQ_OVFL) */
    uint32_t rx_overruns;
} hal_can_counters;

/* Open the bus with these acceptance filters (1..8 of them).
 * Returns HAL_OK, HAL_EINVAL (n out of range or an ID wider than 29 bits),
 * or HAL_ENODEV (no such interface / controller did not start). Thread only, once. */
hal_status hal_can_start(const hal_can_filter *filters, unsigned n);

/* Queue one frame for transmission; never blocks.
 * Returns HAL_OK, HAL_EINVAL (dlc > 8 or ID wider than 29 bits), HAL_EBUSY (queue
 * full: the frame is dropped and counted) or HAL_EIO (bus-off). ISR-safe. */
hal_status hal_can_send(const hal_can_frame *frame);

/* Snapshot of the controller's error counters. ISR-safe. */
void hal_can_get_counters(hal_can_counters *out);

/* Implemented by the application: one received frame. Called by the port only,
 * from its RX interrupt; must not block. */
void fw_isr_can_rx(const hal_can_frame *frame);

#endif /* HAL_CAN_H */
