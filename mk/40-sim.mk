# host_sim: flywheel-sim (firmware + SocketCAN HAL port + simulated plant), make run,
# its test suite (over vcan, via host_sim/with-vcan) and benches. See docs/host_sim.md.
SIM_DIR := host_sim
SIM_OBJ := $(BUILD)/host/obj/sim
SIM_CFLAGS := $(HOST_CFLAGS) -Ihost_sim -Itools/gaingen
SIM_PLANT_SRCS := $(SIM_DIR)/sim_plant.c $(SIM_DIR)/sim_args.c $(SIM_DIR)/sim_sysid.c
SIM_HDRS := $(wildcard $(SIM_DIR)/*.h) tools/gaingen/motors.def

HOST_BINS += $(HOST_BIN)/flywheel-sim

# Until firmware/app exports its sources, flywheel-sim is the SysId recorder only.
$(HOST_BIN)/flywheel-sim: $(SIM_DIR)/sim_main.c $(SIM_PLANT_SRCS) $(SIM_DIR)/sim_run_none.c $(SIM_HDRS)
	@mkdir -p $(@D)
	$(CC) $(SIM_CFLAGS) $(filter %.c,$^) -lm -o $@

.PHONY: sim-sysid
sim-sysid: $(HOST_BIN)/flywheel-sim
