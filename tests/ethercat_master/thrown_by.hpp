// The master::Error a test expects a call to throw, for its message and codes.
#pragma once

#include <gtest/gtest.h>

#include "gearshift/ethercat_master/error.hpp"

namespace gearshift::ethercat::master::testing_support {

template <typename Body>
Error thrown_by(Body&& body) {
  try {
    body();
  } catch (const Error& error) {
    return error;
  }
  ADD_FAILURE() << "no master::Error thrown";
  return Error("(no exception)");
}

}  // namespace gearshift::ethercat::master::testing_support
