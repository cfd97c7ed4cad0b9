/PROG  TEND
/ATTR
OWNER		= MNEDITOR;
COMMENT		= "machine tending";
PROG_SIZE	= 1234;
LINE_COUNT	= 17;
PROTECT		= READ_WRITE;
DEFAULT_GROUP	= 1,*,*,*,*;
/MN
   1:  UFRAME_NUM=0 ;
   2:  UTOOL_NUM=1 ;
   3:  LBL[1] ;
   4:J P[1:HOME] 100% FINE    ;
   5:J P[2] 80% CNT50    ;
   6:  !open the gripper ;
   7:  DO[101]=ON ;
   8:  WAIT   0.50(sec) ;
   9:J P[3:pick] 50% CNT100    ;
  10:  WAIT DI[1]=ON    ;
  11:  IF DI[2]=OFF,JMP LBL[2] ;
  12:J P[4] 100% FINE    ;
  13:C P[5]    
    :  P[6] 200mm/sec FINE    ;
  14:  LBL[2] ;
  15:J P[2] 80% CNT50    ;
  16:  CALL CHECK_PART    ;
  17:  JMP LBL[1] ;
/POS
P[1:"HOME"]{
   GP1:
	UF : 0, UT : 1,
	J1=     0.000 deg,	J2=     0.000 deg,	J3=     0.000 deg,
	J4=     0.000 deg,	J5=   -90.000 deg,	J6=     0.000 deg
};
P[2]{
   GP1:
	UF : 0, UT : 1,
	J1=    20.000 deg,	J2=    10.000 deg,	J3=   -10.000 deg,
	J4=     0.000 deg,	J5=   -80.000 deg,	J6=     5.000 deg
};
P[3:"pick"]{
   GP1:
	UF : 0, UT : 1,
	J1=    30.000 deg,	J2=    20.000 deg,	J3=   -15.000 deg,
	J4=     5.000 deg,	J5=   -70.000 deg,	J6=    10.000 deg
};
P[4]{
   GP1:
	UF : 0, UT : 1,
	J1=    40.000 deg,	J2=    15.000 deg,	J3=   -20.000 deg,
	J4=     0.000 deg,	J5=   -75.000 deg,	J6=     0.000 deg
};
P[5]{
   GP1:
	UF : 0, UT : 1,
	J1=    45.000 deg,	J2=    18.000 deg,	J3=   -18.000 deg,
	J4=     0.000 deg,	J5=   -72.000 deg,	J6=     0.000 deg
};
P[6]{
   GP1:
	UF : 0, UT : 1,
	J1=    50.000 deg,	J2=    15.000 deg,	J3=   -20.000 deg,
	J4=     0.000 deg,	J5=   -75.000 deg,	J6=     0.000 deg
};
/END
