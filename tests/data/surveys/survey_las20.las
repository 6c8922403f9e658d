~Version Information
 VERS.                 2.0 :   CWLS LOG ASCII STANDARD - VERSION 2.0
 WRAP.                  NO :   ONE LINE PER DEPTH STEP
~Well Information
#MNEM.UNIT       DATA                        DESCRIPTION
#---------     -----------------------     -----------------------
 STRT.M         0.0000                     :START DEPTH
 STOP.M         1640.0000                  :STOP DEPTH
 STEP.M         0.0000                     :STEP (irregular survey stations)
 NULL.          -999.25                    :NULL VALUE
 COMP.          DETF DEMO OPERATING        :COMPANY
 WELL.          DEMO 25/11-G-4             :WELL
 FLD .          DEMO FIELD                 :FIELD
 LOC .          58 52 01.2 N 2 33 40.1 E   :LOCATION
 SRVC.          DEMO MWD SERVICES          :SERVICE COMPANY
 DATE.          2022-11-30                 :DATE
 UWI .          NO-25/11-G-4               :UNIQUE WELL ID
~Curve Information
#MNEM.UNIT          API CODE      :DESCRIPTION
 DEPT.M                           :Measured Depth
 INCL.DEG                         :Inclination
 AZIM.DEG                         :Azimuth (true north)
 TVD .M                           :True Vertical Depth
~Parameter Information
 EKB .M            25.0            :Elevation of kelly bushing
~Other
 Definitive survey, minimum curvature.
~ASCII   DEPT        INCL        AZIM         TVD
        0.00        0.00        0.00        0.00
      250.00        0.46      117.32      250.00
      500.00        0.17       54.68      499.99
      530.00        3.05       44.96      529.98
      560.00        6.07       45.18      559.88
      590.00        8.97       45.21      589.62
      620.00       11.97       45.56      619.12
      650.00       14.82       45.73      648.30
      680.00       17.73       45.50      677.09
      710.00       20.73       45.54      705.41
      740.00       23.63       44.71      733.19
      770.00       26.51       45.45      760.36
      800.00       29.52       44.53      786.84
      830.00       32.43       44.33      812.56
      860.00       35.34       45.10      837.47
      890.00       38.32       45.33      861.48
      920.00       41.19       45.54      884.54
      950.00       44.34       45.38      906.56
      980.00       47.41       45.56      927.44
     1010.00       50.29       44.94      947.18
     1040.00       53.16       45.45      965.76
     1070.00       56.17       44.37      983.11
     1100.00       59.16       45.44      999.16
     1130.00       62.17       44.39     1013.85
     1160.00       65.30       44.29     1027.13
     1190.00       68.41       45.76     1038.92
     1220.00       71.48       45.71     1049.20
     1250.00       74.49       44.55     1057.98
     1280.00       77.48       45.38     1065.25
     1310.00       80.56       44.81     1070.96
     1340.00       83.70       44.26     1075.07
     1370.00       86.70       44.26     1077.58
     1400.00       88.00       45.78     1078.96
     1430.00       87.58       45.58     1080.12
     1460.00       88.76       45.23     1081.08
     1490.00       87.48       44.97     1082.06
     1520.00       88.44       44.51     1083.13
     1550.00       87.85       44.51     1084.10
     1580.00       88.67       45.50     1085.01
     1610.00       88.79       45.30     1085.68
     1640.00       88.26       44.47     1086.45
