// Unit tests of the XM430-W350 / XL430-W250 control tables as data (shared/DYNAMIXEL.md and
// the ROBOTIS e-manual control-table pages).
#include "armlab/dxl/control_table.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace armlab::dxl {
namespace {

// Every address named in reg::, with the name the table must give it on the XM430.
struct Named {
  std::uint16_t address;
  std::string_view name;
};
constexpr auto kRegisters = std::to_array<Named>({
    {reg::kModelNumber, "Model Number"},
    {reg::kModelInformation, "Model Information"},
    {reg::kFirmwareVersion, "Firmware Version"},
    {reg::kId, "ID"},
    {reg::kBaudRate, "Baud Rate"},
    {reg::kReturnDelayTime, "Return Delay Time"},
    {reg::kDriveMode, "Drive Mode"},
    {reg::kOperatingMode, "Operating Mode"},
    {reg::kSecondaryId, "Secondary(Shadow) ID"},
    {reg::kProtocolType, "Protocol Type"},
    {reg::kHomingOffset, "Homing Offset"},
    {reg::kMovingThreshold, "Moving Threshold"},
    {reg::kTemperatureLimit, "Temperature Limit"},
    {reg::kMaxVoltageLimit, "Max Voltage Limit"},
    {reg::kMinVoltageLimit, "Min Voltage Limit"},
    {reg::kPwmLimit, "PWM Limit"},
    {reg::kCurrentLimit, "Current Limit"},
    {reg::kVelocityLimit, "Velocity Limit"},
    {reg::kMaxPositionLimit, "Max Position Limit"},
    {reg::kMinPositionLimit, "Min Position Limit"},
    {reg::kStartupConfiguration, "Startup Configuration"},
    {reg::kShutdown, "Shutdown"},
    {reg::kTorqueEnable, "Torque Enable"},
    {reg::kLed, "LED"},
    {reg::kStatusReturnLevel, "Status Return Level"},
    {reg::kRegisteredInstruction, "Registered Instruction"},
    {reg::kHardwareErrorStatus, "Hardware Error Status"},
    {reg::kVelocityIGain, "Velocity I Gain"},
    {reg::kVelocityPGain, "Velocity P Gain"},
    {reg::kPositionDGain, "Position D Gain"},
    {reg::kPositionIGain, "Position I Gain"},
    {reg::kPositionPGain, "Position P Gain"},
    {reg::kFeedforward2ndGain, "Feedforward 2nd Gain"},
    {reg::kFeedforward1stGain, "Feedforward 1st Gain"},
    {reg::kBusWatchdog, "Bus Watchdog"},
    {reg::kGoalPwm, "Goal PWM"},
    {reg::kGoalCurrent, "Goal Current"},
    {reg::kGoalVelocity, "Goal Velocity"},
    {reg::kProfileAcceleration, "Profile Acceleration"},
    {reg::kProfileVelocity, "Profile Velocity"},
    {reg::kGoalPosition, "Goal Position"},
    {reg::kRealtimeTick, "Realtime Tick"},
    {reg::kMoving, "Moving"},
    {reg::kMovingStatus, "Moving Status"},
    {reg::kPresentPwm, "Present PWM"},
    {reg::kPresentCurrent, "Present Current"},
    {reg::kPresentVelocity, "Present Velocity"},
    {reg::kPresentPosition, "Present Position"},
    {reg::kVelocityTrajectory, "Velocity Trajectory"},
    {reg::kPositionTrajectory, "Position Trajectory"},
    {reg::kPresentInputVoltage, "Present Input Voltage"},
    {reg::kPresentTemperature, "Present Temperature"},
    {reg::kBackupReady, "Backup Ready"},
});

const ModelInfo& xm() {
  const ModelInfo* m = find_model(kModelXM430W350);
  if (m == nullptr) throw std::runtime_error("XM430-W350 missing");
  return *m;
}
const ModelInfo& xl() {
  const ModelInfo* m = find_model(kModelXL430W250);
  if (m == nullptr) throw std::runtime_error("XL430-W250 missing");
  return *m;
}

TEST(ControlTable, FindModelByNumberAndName) {
  ASSERT_NE(nullptr, find_model(std::uint16_t{1020}));
  EXPECT_EQ("XM430-W350", find_model(std::uint16_t{1020})->name);
  ASSERT_NE(nullptr, find_model(std::uint16_t{1060}));
  EXPECT_EQ("XL430-W250", find_model(std::uint16_t{1060})->name);
  EXPECT_EQ(nullptr, find_model(std::uint16_t{1030}));  // XM430-W210: not on the RX200
  EXPECT_EQ(nullptr, find_model(std::uint16_t{0}));

  EXPECT_EQ(find_model(std::uint16_t{1020}), find_model(std::string_view("XM430-W350")));
  EXPECT_EQ(find_model(std::uint16_t{1060}), find_model(std::string_view("XL430-W250")));
  EXPECT_EQ(find_model(std::uint16_t{1020}), find_model(std::string_view("xm430-w350")));
  EXPECT_EQ(nullptr, find_model(std::string_view("XM999")));
  EXPECT_EQ(nullptr, find_model(std::string_view("")));
  EXPECT_EQ(nullptr, find_model(std::string_view("XM430-W35")));

  ASSERT_EQ(2U, known_models().size());
  EXPECT_EQ(kModelXM430W350, known_models()[0].model_number);
  EXPECT_EQ(kModelXL430W250, known_models()[1].model_number);
}

TEST(ControlTable, ModelFacts) {
  EXPECT_TRUE(xm().has_current_sensing);
  EXPECT_FALSE(xl().has_current_sensing);
  EXPECT_DOUBLE_EQ(4.1, xm().stall_torque);
  EXPECT_DOUBLE_EQ(1.5, xl().stall_torque);
  EXPECT_NEAR(46.0 * 2 * 3.14159265358979 / 60, xm().no_load_speed, 1e-9);
  EXPECT_NEAR(61.0 * 2 * 3.14159265358979 / 60, xl().no_load_speed, 1e-9);
  EXPECT_DOUBLE_EQ(353.5, xm().gear_ratio);
  EXPECT_DOUBLE_EQ(258.5, xl().gear_ratio);
  // Fast Sync Read needs firmware 45 or later.
  EXPECT_GE(xm().default_firmware, 45);
  EXPECT_GE(xl().default_firmware, 45);
}

TEST(ControlTable, EveryRegisterAddressExistsInTheXmTable) {
  for (const Named& r : kRegisters) {
    const ControlItem* item = find_item(xm(), r.address);
    ASSERT_NE(nullptr, item) << "address " << r.address << " (" << r.name << ")";
    EXPECT_EQ(r.name, item->name) << "address " << r.address;
    EXPECT_EQ(item, find_item(xm(), r.name)) << r.name;
  }
}

TEST(ControlTable, EveryRegisterAddressButCurrentOnesExistsInTheXlTable) {
  for (const Named& r : kRegisters) {
    const ControlItem* item = find_item(xl(), r.address);
    if (r.address == reg::kCurrentLimit || r.address == reg::kGoalCurrent) {
      EXPECT_EQ(nullptr, item) << "address " << r.address << " (" << r.name << ") on the XL";
      EXPECT_EQ(nullptr, item_covering(xl(), r.address)) << "address " << r.address;
      continue;
    }
    ASSERT_NE(nullptr, item) << "address " << r.address << " (" << r.name << ")";
    if (r.address == reg::kPresentCurrent) {
      EXPECT_EQ("Present Load", item->name);  // 0.1 % units on the XL
      EXPECT_EQ("0.1 %", item->unit);
    } else {
      EXPECT_EQ(r.name, item->name) << "address " << r.address;
    }
  }
}

TEST(ControlTable, KeyItemSizesAreasAndAccess) {
  struct Expect {
    std::uint16_t address;
    std::uint8_t size;
    Area area;
    Access access;
    bool is_signed;
  };
  const std::array<Expect, 12> expect{{
      {reg::kModelNumber, 2, Area::kEeprom, Access::kRead, false},
      {reg::kId, 1, Area::kEeprom, Access::kReadWrite, false},
      {reg::kBaudRate, 1, Area::kEeprom, Access::kReadWrite, false},
      {reg::kDriveMode, 1, Area::kEeprom, Access::kReadWrite, false},
      {reg::kHomingOffset, 4, Area::kEeprom, Access::kReadWrite, true},
      {reg::kTorqueEnable, 1, Area::kRam, Access::kReadWrite, false},
      {reg::kHardwareErrorStatus, 1, Area::kRam, Access::kRead, false},
      {reg::kGoalPwm, 2, Area::kRam, Access::kReadWrite, true},
      {reg::kProfileVelocity, 4, Area::kRam, Access::kReadWrite, false},
      {reg::kGoalPosition, 4, Area::kRam, Access::kReadWrite, true},
      {reg::kPresentCurrent, 2, Area::kRam, Access::kRead, true},
      {reg::kPresentPosition, 4, Area::kRam, Access::kRead, true},
  }};
  for (const ModelInfo* model : {&xm(), &xl()}) {
    for (const Expect& e : expect) {
      const ControlItem* item = find_item(*model, e.address);
      ASSERT_NE(nullptr, item) << model->name << " address " << e.address;
      EXPECT_EQ(e.size, item->size) << model->name << " " << item->name;
      EXPECT_EQ(e.area, item->area) << model->name << " " << item->name;
      EXPECT_EQ(e.access, item->access) << model->name << " " << item->name;
      EXPECT_EQ(e.is_signed, item->is_signed) << model->name << " " << item->name;
    }
  }
  EXPECT_EQ(116, find_item(xm(), "Goal Position")->address);
  EXPECT_EQ(132, find_item(xm(), "present position")->address);  // names ignore case
  EXPECT_EQ(7, find_item(xl(), "ID")->address);
  EXPECT_EQ(nullptr, find_item(xm(), "Goal Torque"));
}

TEST(ControlTable, DefaultsFromTheEmanual) {
  // Values "XM / XL" from shared/DYNAMIXEL.md.
  struct Default {
    std::uint16_t address;
    std::int64_t xm;
    std::int64_t xl;
  };
  const std::array<Default, 17> defaults{{
      {reg::kModelNumber, 1020, 1060},
      {reg::kId, 1, 1},
      {reg::kBaudRate, 1, 1},
      {reg::kReturnDelayTime, 250, 250},
      {reg::kOperatingMode, 3, 3},
      {reg::kSecondaryId, 255, 255},
      {reg::kProtocolType, 2, 2},
      {reg::kTemperatureLimit, 80, 72},
      {reg::kMaxVoltageLimit, 160, 140},
      {reg::kMinVoltageLimit, 95, 60},
      {reg::kPwmLimit, 885, 885},
      {reg::kVelocityLimit, 200, 265},
      {reg::kMaxPositionLimit, 4095, 4095},
      {reg::kShutdown, 52, 52},
      {reg::kStatusReturnLevel, 2, 2},
      {reg::kVelocityIGain, 1920, 1000},
      {reg::kPositionPGain, 800, 640},
  }};
  for (const Default& d : defaults) {
    ASSERT_NE(nullptr, find_item(xm(), d.address)) << d.address;
    ASSERT_NE(nullptr, find_item(xl(), d.address)) << d.address;
    EXPECT_EQ(d.xm, find_item(xm(), d.address)->default_value) << find_item(xm(), d.address)->name;
    EXPECT_EQ(d.xl, find_item(xl(), d.address)->default_value) << find_item(xl(), d.address)->name;
  }
  EXPECT_EQ(0, find_item(xm(), reg::kPositionDGain)->default_value);
  EXPECT_EQ(4000, find_item(xl(), reg::kPositionDGain)->default_value);
  EXPECT_EQ(1193, find_item(xm(), reg::kCurrentLimit)->default_value);
}

TEST(ControlTable, ItemsSortedNonOverlappingWithDefaultsInRange) {
  for (const ModelInfo& model : known_models()) {
    ASSERT_FALSE(model.items.empty()) << model.name;
    for (std::size_t i = 0; i < model.items.size(); ++i) {
      const ControlItem& it = model.items[i];
      EXPECT_TRUE(it.size == 1 || it.size == 2 || it.size == 4)
          << model.name << " " << it.name << " size " << int{it.size};
      EXPECT_LE(it.min, it.max) << model.name << " " << it.name;
      EXPECT_LE(it.min, it.default_value) << model.name << " " << it.name;
      EXPECT_LE(it.default_value, it.max) << model.name << " " << it.name;
      EXPECT_EQ(it.address < 64 ? Area::kEeprom : Area::kRam, it.area)
          << model.name << " " << it.name << " at " << it.address;
      EXPECT_FALSE(it.name.empty()) << model.name << " at " << it.address;
      if (i + 1 < model.items.size()) {
        const ControlItem& next = model.items[i + 1];
        EXPECT_LE(it.address + it.size, next.address)
            << model.name << ": " << it.name << " (" << it.address << ", " << int{it.size}
            << " bytes) overlaps " << next.name << " (" << next.address << ")";
      }
      // The model's own number is the Model Number default.
      if (it.address == reg::kModelNumber) {
        EXPECT_EQ(model.model_number, it.default_value);
      }
    }
  }
}

TEST(ControlTable, ItemCoveringInsideItemsAndOnReservedBytes) {
  // Inside a 4-byte item: every byte maps to it.
  for (std::uint16_t a = 132; a < 136; ++a) {
    const ControlItem* item = item_covering(xm(), a);
    ASSERT_NE(nullptr, item) << "address " << a;
    EXPECT_EQ(reg::kPresentPosition, item->address) << "address " << a;
  }
  EXPECT_EQ(reg::kGoalPosition, item_covering(xm(), 119)->address);
  EXPECT_EQ(reg::kModelNumber, item_covering(xl(), 1)->address);
  EXPECT_EQ(reg::kPresentVelocity, item_covering(xl(), 131)->address);
  // Reserved bytes: between Protocol Type (13) and Homing Offset (20), after Hardware Error
  // Status (70), and past the end.
  for (const std::uint16_t a :
       std::to_array<std::uint16_t>({14, 19, 28, 71, 75, 86, 148, 200, 65535})) {
    EXPECT_EQ(nullptr, item_covering(xm(), a)) << "address " << a;
    EXPECT_EQ(nullptr, item_covering(xl(), a)) << "address " << a;
  }
  // Current Limit's bytes are reserved on the XL.
  EXPECT_EQ(nullptr, item_covering(xl(), 39));
  EXPECT_EQ(reg::kCurrentLimit, item_covering(xm(), 39)->address);
  // find_item only matches an item's first byte.
  EXPECT_EQ(nullptr, find_item(xm(), 133));
}

TEST(ControlTable, TableEndIsOnePastBackupReady) {
  EXPECT_EQ(148, table_end(xm()));
  EXPECT_EQ(148, table_end(xl()));
  EXPECT_EQ(nullptr, item_covering(xm(), table_end(xm())));
  EXPECT_NE(nullptr, item_covering(xm(), static_cast<std::uint16_t>(table_end(xm()) - 1)));
}

}  // namespace
}  // namespace armlab::dxl
