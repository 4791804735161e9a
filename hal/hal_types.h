/*
 * hal_types.h - return codes shared by every HAL function.
 *
 * The HAL is the contract between the portable firmware (firmware/) and one port
 * (host_sim/, hal/stm32f4/, hal/mock/). Exactly one port is linked into a build;
 * the Makefile chooses it. Nothing in firmware/ includes a port header.
 *
 * Context rules, stated on every function: "ISR-safe" means it may be called from
 * interrupt context and from thread context; "thread only" means never from an ISR.
 */
#ifndef HAL_TYPES_H
#define HAL_TYPES_H

typedef enum hal_status {
    HAL_OK = 0,      /* done */
    HAL_EINVAL = -1, /* an argument is out of its documented range; nothing changed */
    HAL_EBUSY = -2,  /* the resource is full right now (e.g. TX queue); try later */
    HAL_EIO = -3,    /* the peripheral is in error (e.g. CAN bus-off, sensor fault) */
    HAL_ENODEV = -4, /* the peripheral or interface does not exist or is down */
} hal_status;

#endif /* HAL_TYPES_H */
