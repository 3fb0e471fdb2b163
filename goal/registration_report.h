// The registration's verdict and figures as JSON: one shape for `i2a
// register --json` and the goal stage's report.json (t_obj.verdict), so a
// reader finds the same fields in both.
#pragma once

#include <string>

#include "goal/json_writer.h"
#include "goal/registration.h"

namespace i2a::goal {

// Writes an object: verdict, reasons, fitness figures and the alternatives
// (each as a 4x4 source -> target matrix, origin convention, with its
// relative rank and its angle from the estimate).
void write_registration_verdict(JsonWriter& j, const RegistrationResult& r);

// One line for stderr: the verdict, its reasons and the alternatives'
// angles and ranks ("" when confident).
std::string registration_verdict_line(const RegistrationResult& r);

}  // namespace i2a::goal
