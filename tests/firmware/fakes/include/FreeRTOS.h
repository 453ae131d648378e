/* Host fake of the FreeRTOS subset the firmware uses (upstream names). */
#ifndef FAKE_FREERTOS_H
#define FAKE_FREERTOS_H
#include <stddef.h>
#include <stdint.h>
typedef long BaseType_t;
typedef unsigned long UBaseType_t;
typedef uint32_t TickType_t;
#define portBASE_TYPE long
#define pdTRUE ((BaseType_t)1)
#define pdFALSE ((BaseType_t)0)
#define pdPASS pdTRUE
#define portMAX_DELAY ((TickType_t)0xffffffffUL)
#define configMINIMAL_STACK_SIZE 150
#define portYIELD() ((void)0)
#define M2T(X) ((unsigned int)(X))
#define T2M(X) ((unsigned int)(X))
typedef uint32_t StackType_t; /* the Cortex-M4 port's */
typedef struct {
  void *dummy[24];
} StaticTask_t;
#endif
