# A user       ( # smallest rotation·mappin x = 0
 , [14, -12], [28, 12], [6, 12], [0, 8]]
