// teensy_pwm.h — hal::Pwm over analogWriteFrequency / analogWriteResolution / analogWrite.
#pragma once

#include "hal/pwm.h"

namespace ah::hal {

Pwm &teensy_pwm();

}  // namespace ah::hal
