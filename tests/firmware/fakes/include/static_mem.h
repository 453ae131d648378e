/* Host fake of upstream's static_mem.h (src/modules/interface): the task's
 * stack and control block in static memory, created with xTaskCreateStatic. */
#ifndef FAKE_STATIC_MEM_H
#define FAKE_STATIC_MEM_H
#include "FreeRTOS.h"
#include "task.h"
#define STATIC_MEM_TASK_ALLOC(NAME, STACK_DEPTH)                \
  static const int osSys_##NAME##StackDepth = (STACK_DEPTH);   \
  static StackType_t osSys_##NAME##StackBuffer[(STACK_DEPTH)]; \
  static StaticTask_t osSys_##NAME##TaskBuffer
#define STATIC_MEM_TASK_CREATE(NAME, FUNCTION, TASK_NAME, PARAMETERS, PRIORITY)                          \
  xTaskCreateStatic((FUNCTION), (TASK_NAME), osSys_##NAME##StackDepth, (PARAMETERS), (PRIORITY), \
                    osSys_##NAME##StackBuffer, &osSys_##NAME##TaskBuffer)
#endif
