#include "gearshift/ethercat_sim/slave_application.hpp"

namespace gearshift::ethercat::sim {

void EchoApplication::bind(ObjectDictionary& dictionary) {
  output_word_ = dictionary.find(0x7000, 1);
  input_word_ = dictionary.find(0x6000, 1);
  input_value_ = dictionary.find(0x6000, 2);
  cycle_count_ = dictionary.find(0x6000, 3);
}

void EchoApplication::cycle(const CycleContext& /*context*/) noexcept {
  ++cycles_;
  if (output_word_ != nullptr && input_word_ != nullptr) {
    input_word_->set_unsigned(output_word_->as_unsigned());
  }
  if (input_value_ != nullptr) {
    input_value_->set_unsigned(cycles_);  // INTEGER32: the same bits, wrapping
  }
  if (cycle_count_ != nullptr) {
    cycle_count_->set_unsigned(cycles_);
  }
}

}  // namespace gearshift::ethercat::sim
