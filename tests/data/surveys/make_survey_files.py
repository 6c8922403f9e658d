"""Regenerate the survey export fixtures in this folder (run once; the outputs are committed).

    /work/venv/bin/python tests/data/surveys/make_survey_files.py

Each well is a plausible J/horizontal profile: a near-vertical section with small MWD noise, a
build at about 3 deg/30 m (3 deg/100 ft), then a lateral near 90 deg. TVD, N/S, E/W and DLS are
computed by minimum curvature from the rounded MD/Inc/Azi, so the files are self-consistent.
The random generator is seeded: re-running gives identical files.
"""
from __future__ import annotations

import math
import random
from pathlib import Path

HERE = Path(__file__).parent


def stations(kop, build_rate, course, target_azi, lateral_len, lateral_course, vertical_step,
             seed, inc_max=89.6):
    """(md, inc, azi) lists, rounded to 2 decimals, in the length unit of the arguments.

    build_rate is degrees per `course` length; stations every `course` in the build.
    """
    rng = random.Random(seed)
    md, inc, azi = [0.0], [0.0], [0.0]
    depth = vertical_step
    while depth < kop - 1e-9:  # near-vertical section: small inclination, wandering azimuth
        md.append(depth)
        inc.append(round(rng.uniform(0.08, 0.55), 2))
        azi.append(round(rng.uniform(0.0, 359.99), 2))
        depth += vertical_step
    md.append(kop)
    inc.append(round(rng.uniform(0.1, 0.4), 2))
    azi.append(round(target_azi + rng.uniform(-15, 15), 2))
    angle = inc[-1]
    while angle < inc_max - 1e-9:  # build section
        angle = min(angle + build_rate + rng.uniform(-0.15, 0.15), inc_max)
        md.append(round(md[-1] + course, 2))
        inc.append(round(angle, 2))
        azi.append(round(target_azi + rng.uniform(-0.8, 0.8), 2))
    end = md[-1] + lateral_len
    while md[-1] + lateral_course <= end + 1e-9:  # lateral
        md.append(round(md[-1] + lateral_course, 2))
        inc.append(round(inc_max + rng.uniform(-0.6, 0.9), 2))
        azi.append(round(target_azi + rng.uniform(-0.6, 0.6), 2))
    return md, inc, azi


def min_curvature(md, inc, azi, dls_course):
    """TVD, N/S, E/W (same unit as md) and DLS (deg per dls_course) by minimum curvature."""
    tvd, ns, ew, dls = [0.0], [0.0], [0.0], [0.0]
    for k in range(1, len(md)):
        i1, i2 = math.radians(inc[k - 1]), math.radians(inc[k])
        a1, a2 = math.radians(azi[k - 1]), math.radians(azi[k])
        dmd = md[k] - md[k - 1]
        cos_dl = (math.cos(i2 - i1) - math.sin(i1) * math.sin(i2) * (1 - math.cos(a2 - a1)))
        dl = math.acos(max(-1.0, min(1.0, cos_dl)))
        rf = 1.0 if dl < 1e-9 else 2.0 / dl * math.tan(dl / 2.0)
        ns.append(ns[-1] + dmd / 2 * (math.sin(i1) * math.cos(a1) + math.sin(i2) * math.cos(a2)) * rf)
        ew.append(ew[-1] + dmd / 2 * (math.sin(i1) * math.sin(a1) + math.sin(i2) * math.sin(a2)) * rf)
        tvd.append(tvd[-1] + dmd / 2 * (math.cos(i1) + math.cos(i2)) * rf)
        dls.append(math.degrees(dl) / dmd * dls_course if dmd > 0 else 0.0)
    return tvd, ns, ew, dls


def compass_report_ft():
    """1. Compass/EDM 'Survey Report' CSV in feet with a preamble and a footer."""
    md, inc, azi = stations(kop=1500.0, build_rate=3.0, course=100.0, target_azi=137.5,
                            lateral_len=1500.0, lateral_course=100.0, vertical_step=300.0,
                            seed=11)
    tvd, ns, ew, dls = min_curvature(md, inc, azi, 100.0)
    vs_azi = 137.5
    lines = [
        "DETF Demo Operating Company",
        "Survey Report",
        "",
        "Company:,DETF Demo Operating Company,Local Co-ordinate Reference:,Well DEMO-7H",
        "Project:,Permian Demo Basin,TVD Reference:,KB @ 3120.0usft (H&P 641)",
        "Site:,Pad 14, Section 22,MD Reference:,KB @ 3120.0usft (H&P 641)",
        "Well:,DEMO-7H,North Reference:,Grid",
        "Wellbore:,OH,Survey Calculation Method:,Minimum Curvature",
        "Design:,Actual MWD,Database:,EDM 5000.16 Single User Db",
        f"Vertical Section Azimuth:,{vs_azi:.2f}",
        "",
        "Measured Depth ( ft ),Inclination ( ° ),Azimuth Grid ( deg ),TVD ( ft ),N/S ( ft ),"
        "E/W ( ft ),DLS ( °/100ft )",
    ]
    for row in zip(md, inc, azi, tvd, ns, ew, dls):
        lines.append(",".join(f"{v:.2f}" for v in row))
    lines += ["", "End of report", f"Total stations: {len(md)}",
              "Printed 2024-03-11 09:42 by COMPASS"]
    (HERE / "compass_survey_report_ft.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


def mwd_contractor_m():
    """2. MWD contractor CSV in metres: a short job block, then MD[m],Incl[deg],Azim[deg],..."""
    md, inc, azi = stations(kop=420.0, build_rate=3.0, course=30.0, target_azi=248.0,
                            lateral_len=390.0, lateral_course=30.0, vertical_step=140.0,
                            seed=22, inc_max=88.7)
    tvd, ns, ew, dls = min_curvature(md, inc, azi, 30.0)
    lines = ["Job No,NO-2207-MWD-0419",
             "Well,15/9-F-21 A",
             "Rig,Demo Driller",
             "MD[m],Incl[deg],Azim[deg],TVD[m],NS[m],EW[m],DLS[deg/30m],GTF[deg],Comment"]
    for k, row in enumerate(zip(md, inc, azi, tvd, ns, ew, dls)):
        comment = "Tie-in" if k == 0 else ("Last MWD survey" if k == len(md) - 1 else "")
        gtf = "" if k == 0 else f"{(azi[k] - azi[k - 1]) % 360:.1f}"
        lines.append(",".join(f"{v:.2f}" for v in row) + f",{gtf},{comment}")
    (HERE / "mwd_contractor_m.csv").write_text("\r\n".join(lines) + "\r\n", encoding="utf-8")


def gyro_units_row_tsv():
    """3. TSV (gyro survey) with the units on their own row under the header."""
    md, inc, azi = stations(kop=2000.0, build_rate=3.0, course=100.0, target_azi=12.0,
                            lateral_len=1000.0, lateral_course=95.0, vertical_step=500.0,
                            seed=33, inc_max=90.3)
    tvd, ns, ew, dls = min_curvature(md, inc, azi, 100.0)
    lines = ["Gyro Survey - Final\tWell: Demo Ranch 3-12H",
             "Surveyed by: Demo Gyro Services\tDate: 2023-09-02",
             "",
             "MD\tInc\tAzi True\tTVD\tNorthing\tEasting\tDLS\tTool",
             "ft\tdeg\tdeg\tft\tft\tft\tdeg/100ft\t"]
    for row in zip(md, inc, azi, tvd, ns, ew, dls):
        lines.append("\t".join(f"{v:.2f}" for v in row) + "\tGWD")
    (HERE / "gyro_units_row.tsv").write_text("\n".join(lines) + "\n", encoding="utf-8")


def semicolon_decimal_comma():
    """4. European Excel 'CSV (semicolon)' export: cp1252, decimal commas, '.' thousands."""
    md, inc, azi = stations(kop=600.0, build_rate=3.0, course=30.0, target_azi=305.0,
                            lateral_len=450.0, lateral_course=45.0, vertical_step=150.0,
                            seed=44, inc_max=89.2)
    tvd, ns, ew, dls = min_curvature(md, inc, azi, 30.0)

    def eu(v):  # 1234.5 -> "1.234,50"
        return f"{v:,.2f}".replace(",", "X").replace(".", ",").replace("X", ".")

    lines = ["Bohrung;Demo Feld B-4 H;;;;;",
             "Vermessung;MWD endgültig;;;;;",
             "Einheiten;SI;;;;;",
             ";;;;;;",
             "MD [m];Inc [°];Azi [°];TVD [m];N/S [m];E/W [m];DLS [°/30m]"]
    for row in zip(md, inc, azi, tvd, ns, ew, dls):
        lines.append(";".join(eu(v) for v in row))
    lines.append(";;;;;;")
    (HERE / "semicolon_decimal_comma.csv").write_bytes(
        ("\r\n".join(lines) + "\r\n").encode("cp1252"))


def whitespace_txt():
    """Extra: fixed-column TXT export with a '(m) (°) (°)' units row and a dashed rule."""
    md, inc, azi = stations(kop=300.0, build_rate=2.9, course=30.0, target_azi=75.0,
                            lateral_len=300.0, lateral_course=30.0, vertical_step=100.0,
                            seed=55, inc_max=86.0)
    tvd, ns, ew, dls = min_curvature(md, inc, azi, 30.0)
    lines = ["  DEMO WELL 6507/7-A-3 H   DEFINITIVE SURVEY",
             "  Survey program: 0 - 1500 m MWD+IFR1",
             "",
             "  Measured Depth   Inclination   Azimuth      TVD      N/S      E/W    DLS",
             "      (m)             (°)          (°)        (m)      (m)      (m)  (°/30m)",
             "  " + "-" * 76]
    for row in zip(md, inc, azi, tvd, ns, ew, dls):
        lines.append("".join(f"{v:>12.2f}" for v in row))
    lines += ["  " + "-" * 76, "  End of survey"]
    (HERE / "survey_whitespace.txt").write_text("\n".join(lines) + "\n", encoding="utf-8")


def xlsx_with_title_block():
    """5. XLSX: title block, header with true and grid azimuth, a units row, numeric cells."""
    import openpyxl
    from openpyxl.styles import Font

    md, inc, azi = stations(kop=450.0, build_rate=3.0, course=30.0, target_azi=160.0,
                            lateral_len=300.0, lateral_course=30.0, vertical_step=150.0,
                            seed=66, inc_max=89.9)
    tvd, ns, ew, dls = min_curvature(md, inc, azi, 30.0)
    grid_conv = 1.37  # grid convergence, degrees: grid azimuth = true azimuth - convergence
    wb = openpyxl.Workbook()
    ws = wb.active
    ws.title = "Survey"
    ws["A1"] = "DEFINITIVE SURVEY REPORT"
    ws["A1"].font = Font(bold=True, size=14)
    ws.merge_cells("A1:H1")
    ws["A2"], ws["B2"] = "Operator", "DETF Demo Energy AS"
    ws["A3"], ws["B3"] = "Well", "DEMO 34/10-C-9 H"
    ws["A4"], ws["B4"] = "Grid convergence", grid_conv
    ws["A5"], ws["B5"] = "Calculation", "Minimum Curvature"
    header = ["MD (m)", "Inc (°)", "Azi Grid (°)", "Azi True (°)", "TVD (m)", "N/S (m)",
              "E/W (m)", "Remarks"]
    ws.append([])  # row 6 blank
    ws.append(header)  # row 7
    for c in ws[7]:
        c.font = Font(bold=True)
    for k, row in enumerate(zip(md, inc, azi, tvd, ns, ew)):
        m, i, a, t, n, e = row
        remark = "Tie-on" if k == 0 else None
        ws.append([m, i, round((a - grid_conv) % 360, 2), a, round(t, 2), round(n, 2),
                   round(e, 2), remark])
    last = ws.max_row
    ws.cell(row=last + 2, column=1, value="Report generated by DemoSurvey 3.2")
    wb.properties.creator = "DemoSurvey"
    wb.save(HERE / "survey_title_block.xlsx")


def las_survey():
    """6. LAS 2.0 survey (DEPT/INCL/AZIM/TVD), metres."""
    md, inc, azi = stations(kop=500.0, build_rate=3.0, course=30.0, target_azi=45.0,
                            lateral_len=240.0, lateral_course=30.0, vertical_step=250.0,
                            seed=77, inc_max=88.0)
    tvd, _, _, _ = min_curvature(md, inc, azi, 30.0)
    lines = [
        "~Version Information",
        " VERS.                 2.0 :   CWLS LOG ASCII STANDARD - VERSION 2.0",
        " WRAP.                  NO :   ONE LINE PER DEPTH STEP",
        "~Well Information",
        "#MNEM.UNIT       DATA                        DESCRIPTION",
        "#---------     -----------------------     -----------------------",
        f" STRT.M         {md[0]:.4f}                     :START DEPTH",
        f" STOP.M         {md[-1]:.4f}                  :STOP DEPTH",
        " STEP.M         0.0000                     :STEP (irregular survey stations)",
        " NULL.          -999.25                    :NULL VALUE",
        " COMP.          DETF DEMO OPERATING        :COMPANY",
        " WELL.          DEMO 25/11-G-4             :WELL",
        " FLD .          DEMO FIELD                 :FIELD",
        " LOC .          58 52 01.2 N 2 33 40.1 E   :LOCATION",
        " SRVC.          DEMO MWD SERVICES          :SERVICE COMPANY",
        " DATE.          2022-11-30                 :DATE",
        " UWI .          NO-25/11-G-4               :UNIQUE WELL ID",
        "~Curve Information",
        "#MNEM.UNIT          API CODE      :DESCRIPTION",
        " DEPT.M                           :Measured Depth",
        " INCL.DEG                         :Inclination",
        " AZIM.DEG                         :Azimuth (true north)",
        " TVD .M                           :True Vertical Depth",
        "~Parameter Information",
        " EKB .M            25.0            :Elevation of kelly bushing",
        "~Other",
        " Definitive survey, minimum curvature.",
        "~ASCII   DEPT        INCL        AZIM         TVD",
    ]
    for row in zip(md, inc, azi, tvd):
        lines.append("".join(f"{v:>12.2f}" for v in row))
    (HERE / "survey_las20.las").write_text("\n".join(lines) + "\n", encoding="ascii")


def bad_files():
    """7. Bad files: a non-numeric inclination, no MD column, only one data row."""
    md, inc, azi = stations(kop=300.0, build_rate=3.0, course=30.0, target_azi=200.0,
                            lateral_len=60.0, lateral_course=30.0, vertical_step=100.0,
                            seed=88, inc_max=60.0)
    tvd, ns, ew, _ = min_curvature(md, inc, azi, 30.0)
    rows = [[f"{v:.2f}" for v in r] for r in zip(md, inc, azi, tvd)]
    rows[9][1] = "n/a"  # 4 lines above the data, so this is file line 14
    lines = ["Well,DEMO-BAD-1", "Survey,MWD", "", "MD (m),Inc (deg),Azi (deg),TVD (m)"]
    lines += [",".join(r) for r in rows]
    (HERE / "bad_non_numeric_inc.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")

    lines = ["Well,DEMO-BAD-2", "", "TVD (m),Inc (deg),Azi (deg),N/S (m),E/W (m)"]
    lines += [f"{t:.2f},{i:.2f},{a:.2f},{n:.2f},{e:.2f}"
              for t, i, a, n, e in zip(tvd, inc, azi, ns, ew)]
    (HERE / "bad_no_md_column.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")

    lines = ["Well,DEMO-BAD-3", "Survey,Tie-in only", "",
             "MD (m),Inc (deg),Azi (deg),TVD (m)", "1250.00,12.40,200.15,1238.77", "",
             "End of report"]
    (HERE / "bad_single_row.csv").write_text("\n".join(lines) + "\n", encoding="utf-8")


if __name__ == "__main__":
    compass_report_ft()
    mwd_contractor_m()
    gyro_units_row_tsv()
    semicolon_decimal_comma()
    whitespace_txt()
    xlsx_with_title_block()
    las_survey()
    bad_files()
