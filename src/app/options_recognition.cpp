#include "actiond/app/config.hpp"

namespace actiond::app {

void bind_recognition_options(OptionTable& t, recognition::RecognitionParams& p) {
  (void)t, (void)p;
}

}  // namespace actiond::app
