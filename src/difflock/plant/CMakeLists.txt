difflock_add_module(NAME plant
  SOURCES truck_params.cpp tire.cpp road.cpp layout.cpp dog_clutch.cpp actuators.cpp
          plant.cpp sensors.cpp driver.cpp
  DEPS difflock::common difflock::driveline)
