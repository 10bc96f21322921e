#pragma once
// Parameters of the recognition module, loaded from the [recognition] section of the config file
// (bound in src/app/options_recognition.cpp; defaults here are the shipped defaults).

namespace actiond::recognition {

struct RecognitionParams {};

}  // namespace actiond::recognition
