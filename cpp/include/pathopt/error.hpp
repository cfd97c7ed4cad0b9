#pragma once
//! \file error.hpp The one exception type of pathopt.

#include <stdexcept>
#include <string>

namespace pathopt {

//! Every error pathopt raises: the message says what is wrong and where.
//! Registered once in Python as `pathopt.Error` (a subclass of ValueError).
class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

}  // namespace pathopt
