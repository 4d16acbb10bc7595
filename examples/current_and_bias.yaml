# A scenario for medusa_fourier (seacosim run/hil --scenario): a current sets in, then the
# position sensor reads 3 m off in x for 100 s. examples/fmpy_scenario.py applies the same by hand.
version: 1
events:
  - {time: 100, set: Plant.current_y, value: -0.0331}  # 0.5 v_f along -y (paper 1, section 4.4.2)
  - {time: 400, bias: Controller.x, value: 3.0}        # what the controller reads of x, +3 m
  - {time: 500, release: Controller.x}
