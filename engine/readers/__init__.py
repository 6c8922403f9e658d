"""Files as rigs and survey contractors export them: surveys and hookload logs (text, Excel, LAS).

From the bottom up:

* `tables`: what every reader shares: the bounds on a file (bytes, lines, line length), its bytes as text lines,
  unit words, header cells, number cells, and the `Table` (a header row and the rows around it) that a format
  module hands on;
* `stations`: the survey columns of a table (MD, inclination, azimuth: their names and units) and the stations
  in its rows;
* one module per format: `text` (CSV/TSV/TXT), `excel` (XLSX, bounded before and while openpyxl reads it),
  `las` (LAS 2 via lasio). A format module finds the table in its file and returns a `Table`, or `Stations`
  when the format carries its columns' units itself (LAS);
* on top, what a file is to the engine: `surveys` (`read_survey` -> `SurveyTable` in m and degrees) and
  `hookloads` (`read_measured` -> `Measured` in m and N).
"""
