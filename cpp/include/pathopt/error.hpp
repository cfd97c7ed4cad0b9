#pragma once
//! \file error.hpp The one exception type of pathopt.

#include <stdexcept>
#include <string>
#include <utility>

namespace pathopt {

//! Every error pathopt raises: the message says what is wrong and where. A refused option also names
//! the option (its field name in ProblemOptions / OptimizerOptions; several comma-separated when the
//! combination is refused), so that callers can point at it without parsing the message.
//! Registered once in Python as `pathopt.Error` (a subclass of ValueError, attribute `option`).
class Error : public std::runtime_error {
public:
    explicit Error(const std::string& message, std::string option = {})
        : std::runtime_error(message), option_(std::move(option)) {}
    //! The refused option's name, empty when the error is not about one option [-].
    const std::string& option() const noexcept { return option_; }

private:
    std::string option_;
};

}  // namespace pathopt
