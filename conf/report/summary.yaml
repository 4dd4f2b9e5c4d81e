# The report's headline table (element id="summary", first on the page): one row per result.
# Read by pipeline/report/headline.py from the report's own computed claims and tables -- no
# number of the pipeline is written here. 'source' is what the thesis says (its words and numbers).
# Readers:  {claim: ID, check: NAME}                 the check's measured value
#           {table: ID, column: COL, where: {COL: V}, label: COL, digits: 3, unit: ""}
#                                                    the matching rows' values ("label: value, ...")
#           {table: ID, count_true: COL, where: ...} "n of N" rows with COL true
#           {table: ID, max_abs: COL, where: ...}    the largest |value| of COL
#           {text: "..."}                            a fixed cell (e.g. "no actuator")
# Verdicts (rule, stated in the table's note):
#   claims:  the listed claims' verdicts combined: all reproduced -> reproduced, none reproduced ->
#            not reproduced (or the shared verdict), else partly
#   checks:  the named check of each listed claim: all pass -> reproduced, none -> not reproduced, else partly
#   all_true / fraction_true: a boolean table column: all -> reproduced, none -> not reproduced, else partly
#   at_most: every value of the reader <= threshold -> reproduced, none -> not reproduced, else partly
#   below_zero: the value < 0 (a stable loop) -> reproduced, else not reproduced
#   source_set: the source's own set matches -> reproduced; another set matches -> partly
#               (the numbers are reproduced, not where the source says they come from); none -> not reproduced
#   none: beyond the source, no verdict
rows:
  - result: "(4.1) and where it comes from"
    link: "#table-matrices_41"
    source: "Sec. 4.1: (4.1) computed 'utilizando os dados apresentados na Tabela 1' (3 significant figures)"
    ideal:
      - {label: "Table 1, entries matching", table: matrices_41, count_true: "Table 1 rounds to printed (3 s.f.)"}
      - {label: "Appendix A, entries matching", table: matrices_41, count_true: "Appendix A rounds to printed (3 s.f.)"}
      - {label: "Quanser IP02+weight, 24-in pendulum, J = 0, entries matching", table: matrices_41,
         count_true: "Quanser IP02+weight, LONG_24IN, J = 0 rounds to printed (3 s.f.)"}
    motor: [{text: "force-input model (no motor)"}]
    verdict: {rule: source_set, table: matrices_41, source_column: "Table 1 rounds to printed (3 s.f.)",
              other_columns: ["Appendix A rounds to printed (3 s.f.)",
                              "Quanser IP02+weight, LONG_24IN, J = 0 rounds to printed (3 s.f.)"]}
  - result: "LQR gain (Figs 6–8)"
    link: "#table-lqr_gains"
    source: "Appendix B: K = lqr(Az, Bz, I₄, 1) on the printed (4.1); Figs 6–8 return to the origin"
    ideal:
      - {label: "K", table: lqr_gains, where: {design model: "printed (4.1)"}, columns: [K1, K2, K3, K4], digits: 4}
    motor: [{text: "no motor: Figs 6–8 are the linear (4.1) with force input (the motor's own LQR gains: table motor_lqr)"}]
    verdict: {rule: claims, claims: [C06, C07, C08]}
  - result: "c1 stability limit"
    link: "#claim-T7"
    source: "Ch. 5: 'para c1 > 84, o sistema começa a oscilar de forma crescente'"
    ideal:
      - {label: "c1 boundary", table: c1_boundary, where: {actuator: "ideal force"}, column: "c1 boundary",
         label_column: "parameter set", digits: 4}
      - {label: "Routh–Hurwitz, closed form", table: c1_boundary, where: {actuator: "ideal force", "parameter set": "Appendix A"},
         column: "c1 boundary, Routh–Hurwitz closed form", digits: 4}
    motor:
      - {label: "c1 boundary (Appendix A)", table: c1_boundary, where: {actuator: "DC motor (code Q)"},
         column: "c1 boundary", digits: 4}
      - {text: "so the motor loop that gives the ±15° peaks (row below) does not give 'c1 > 84': table consistency"}
    verdict: {rule: claims, claims: [T7]}
  - result: "±15° peaks of Figs 12–13"
    link: "#claim-C12"
    source: "Sec. 5.3: peaks 'de aproximadamente ±15°' at the cart's reference changes"
    ideal:
      - {label: "Fig. 12 peaks (deg)", claim: C12, check: "peaks at the reference changes ≈ ±15° (deg)"}
      - {label: "Fig. 13 peaks (deg)", claim: C13, check: "peaks at the reference changes ≈ ±15° (deg)"}
    motor:
      - {label: "Fig. 12 peaks (deg)", claim: C12m, check: "peaks at the reference changes ≈ ±15° (deg)"}
      - {label: "Fig. 13 peaks (deg)", claim: C13m, check: "peaks at the reference changes ≈ ±15° (deg)"}
    verdict: {rule: checks, check: "peaks at the reference changes ≈ ±15° (deg)", ideal: [C12, C13], motor: [C12m, C13m]}
  - result: "Minimum supply voltage each scenario needs"
    link: "#table-min_supply_voltage"
    source: "none: the thesis states no supply voltage (A19); the project assumes 12 V, a common rating for this motor class"
    ideal: [{text: "no voltage (ideal force)"}]
    motor:
      - {label: "holds at (V)", table: min_supply_voltage, where: {actuator: dc_motor_lqr}, column: "holds at [V]",
         label_column: figure, digits: 4}
      - {label: "falls at (V)", table: min_supply_voltage, where: {actuator: dc_motor_lqr}, column: "falls at [V]",
         label_column: figure, digits: 4}
    verdict: {rule: none}
  - result: "The text's motor weighting (4.20)"
    link: "#table-motor_lqr"
    source: "(4.20): Q = diag(1e-8, 1e-5, 100) (Appendix C's code: 1e8)"
    ideal: [{text: "no motor"}]
    motor:
      - {label: "largest Re(pole), Fig. 9 loop, text (4.20) (1/s)", table: motor_lqr, where: {weighting: "text (4.20)"},
         column: "largest Re(pole), Fig. 9 loop with the motor [1/s]", digits: 3}
      - {label: "with the code's weighting (1/s)", table: motor_lqr, where: {weighting: "Appendix C code"},
         column: "largest Re(pole), Fig. 9 loop with the motor [1/s]", digits: 3}
    verdict: {rule: below_zero, table: motor_lqr, where: {weighting: "text (4.20)"},
              column: "largest Re(pole), Fig. 9 loop with the motor [1/s]", side: motor}
  - result: "k3 / k4 lower limits"
    link: "#claim-T1"
    source: "Ch. 5: 'para valores pequenos de k3 e k4 o sistema não mantinha o pêndulo em sua posição invertida'"
    ideal:
      - {label: "k3 limit", claim: T1, check: "k3: a lower stability limit exists (eigenvalues, others at nominal)"}
      - {label: "k4 limit", claim: T1, check: "k4: a lower stability limit exists (eigenvalues, others at nominal)"}
    motor: [{text: "not computed"}]
    verdict: {rule: claims, claims: [T1]}
  - result: "NXTway-GS gain"
    link: "#table-tw_nxtway_gain"
    source: "Rocha (2019) gives the model (1)–(34) only, no controller or gain; compared instead with an external source, nxtOSEK's NXTway-GS balancer_param.c (K_F, K_I)"
    ideal:
      - {label: "entries equal at the published digits (Jw = m R²/2)", table: tw_nxtway_gain,
         where: {design: "NXTway-GS (Jw = m R²/2)"}, count_true: "equal at the published digits"}
      - {label: "ours / published", table: tw_nxtway_gain, where: {design: "NXTway-GS (Jw = m R²/2)"},
         column: "ours / published", label_column: state, digits: 4}
    motor: [{text: "the robot's own motor model (design)"}]
    verdict: {rule: fraction_true, table: tw_nxtway_gain, where: {design: "NXTway-GS (Jw = m R²/2)"},
              column: "equal at the published digits"}
  - result: "Regions of attraction"
    link: "#table-roa_summary"
    source: "not studied by the thesis"
    ideal:
      - {label: "recovered, pendulum up and cart settled (%)", table: roa_summary, where: {"bounded by": "nothing (ideal force)"},
         column: "recovered: pendulum up and cart settled (%)", label_column: loop, digits: 3}
      - {label: "pendulum up only (%)", table: roa_summary, where: {"bounded by": "nothing (ideal force)"},
         column: "pendulum up, cart not required (%)", label_column: loop, digits: 3}
      - {label: "recovered, force clipped at the motor's stall force (%)", table: roa_summary,
         where: {"bounded by": "force (ideal, clipped)"}, column: "recovered: pendulum up and cart settled (%)",
         label_column: loop, digits: 3}
      - {label: "two-wheeled robot, recovered (%)", table: roa_summary, where: {"bounded by": "battery voltage (PWM driver)"},
         column: "recovered: pendulum up and cart settled (%)", digits: 3}
    motor:
      - {label: "recovered (%)", table: roa_summary, where: {"bounded by": "supply voltage (DC motor)"},
         column: "recovered: pendulum up and cart settled (%)", label_column: loop, digits: 3}
    verdict: {rule: none}
