#ifndef FAKE_TASK_H
#define FAKE_TASK_H
#include "FreeRTOS.h"
#ifdef __cplusplus
extern "C" {
#endif
typedef void *TaskHandle_t;
typedef void (*TaskFunction_t)(void *);
BaseType_t xTaskCreate(TaskFunction_t fn, const char *name, uint16_t stackDepth, void *params, UBaseType_t prio,
                       TaskHandle_t *handle);
/* NULL on failure (as upstream: NULL buffers); the fake fails when told to. */
TaskHandle_t xTaskCreateStatic(TaskFunction_t fn, const char *name, uint32_t stackDepth, void *params,
                               UBaseType_t prio, StackType_t *stack, StaticTask_t *tcb);
void vTaskDelay(const TickType_t ticks);
TickType_t xTaskGetTickCount(void);
uint32_t ulTaskNotifyTake(BaseType_t clearOnExit, TickType_t ticksToWait);
void vTaskNotifyGiveFromISR(TaskHandle_t task, BaseType_t *higherPriorityTaskWoken);
#ifdef __cplusplus
}
#endif
#endif
