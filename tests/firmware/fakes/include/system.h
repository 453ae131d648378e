#ifndef FAKE_SYSTEM_H
#define FAKE_SYSTEM_H
void systemWaitStart(void);
#endif
