"""Python helpers for MRDamper.fmu: an MR damper (Spencer et al. 1997 Bouc-Wen model) with online
identification of a LuGre model with voltage (Alvarez & Jiménez 2002), of the observer bank of
docs/model.md §7 or of the Bouc-Wen bank of docs/model.md §8, FMI 2.0 or FMI 3.0 Co-Simulation.

    import mrdamper_fmu as mr
    res = mr.run_paper_exp1("alvarez2002")       # dict of numpy arrays keyed by interface names
    mr.nrmse_exp1(res)                          # 0.0228
    bank = mr.run_paper_exp1("spencer1997", identifier="bank")
    mr.nrmse_exp1(bank)                         # 0.0142
    mr.run_paper_exp2("spencer1997", mr.final_bank_theta(bank))   # the bank frozen
    bw = mr.run_paper_exp1("spencer1997", identifier="bw")
    mr.nrmse_exp1(bw)                           # 0.0054
    mr.run_paper_exp2("spencer1997", mr.final_bw_theta(bw), rho=mr.final_bw_rho(bw))
"""

from .fmu import (BANK_THETA, BW_OUTPUTS, BW_REAL_OUTPUTS, BW_THETA, CSV_HEADER, INPUTS, INTEGER_OUTPUTS,
                  OUTPUTS, THETA, DamperFMU, FMIError, FMUNotFoundError, FMUWarning, default_fmu_path,
                  default_start_values, model_description, require_fmu)
from .presets import PLANT_PARAMETERS, PRESET_NAMES, PRESETS, preset, start_values
from .progress import Progress
from .run import (BANK_RATES, BW_RATES, BW_RHOS, EXP2_VOLTAGES, IDENTIFIER_NAMES, IDENTIFIERS,
                  bank_recovered, broadband_inputs, broadband_voltage, bw_recovered, final_bank_theta,
                  final_bw_rho, final_bw_theta, final_theta, frozen_start_values, identifier_model,
                  identifier_target, nrmse, nrmse_broadband, nrmse_exp1, nrmse_exp2, paper_exp1_inputs,
                  paper_exp2_inputs, paper_recovered, plant_sliding, read_csv, recovered, run_broadband,
                  run_paper_exp1, run_paper_exp2, sample_aligned, sample_times, simulate, simulate_csv,
                  time_grid, write_csv)

__version__ = "0.1.0"

__all__ = [
    "BANK_THETA", "BW_OUTPUTS", "BW_REAL_OUTPUTS", "BW_THETA", "CSV_HEADER", "INPUTS", "INTEGER_OUTPUTS",
    "OUTPUTS", "THETA", "DamperFMU", "FMIError", "FMUNotFoundError", "FMUWarning",
    "default_fmu_path", "default_start_values", "model_description", "require_fmu",
    "PLANT_PARAMETERS", "PRESET_NAMES", "PRESETS", "preset", "start_values", "Progress",
    "BANK_RATES", "BW_RATES", "BW_RHOS", "EXP2_VOLTAGES", "IDENTIFIER_NAMES", "IDENTIFIERS",
    "bank_recovered", "broadband_inputs", "broadband_voltage", "bw_recovered", "final_bank_theta",
    "final_bw_rho", "final_bw_theta", "final_theta", "frozen_start_values", "identifier_model",
    "identifier_target", "nrmse", "nrmse_broadband", "nrmse_exp1", "nrmse_exp2", "paper_exp1_inputs",
    "paper_exp2_inputs", "paper_recovered", "plant_sliding", "read_csv", "recovered", "run_broadband",
    "run_paper_exp1", "run_paper_exp2", "sample_aligned", "sample_times", "simulate", "simulate_csv",
    "time_grid", "write_csv",
]
