"""Issue 25: which state limits the FULL model's CVODE step at its converged defaults (0.5 s after
0.2 s of settling, the default case, dry and lubricated; bench/steps_full.json). Run from the
repository root: python bench/steps_full.py"""
import json
import os
import sys
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
import numpy as np
from bearing_cy import Scenario
from run import settled_state
from solvers.options import solver_options
from solvers._cvode import CvodeIntegrator
out={}
for lub in (False, True):
    s=Scenario(lubricated=lub); k=s.kernel(); t0,y0=settled_state(s,k,0.2)
    o=solver_options('cvode',k); i=CvodeIntegrator(k,t0,y0,**o)
    P=i._step_profile(t0+0.5, full=True); nb=k.nb; idx=P['idx']
    kind=np.where(idx<2,'shaft/housing position',np.where(idx<2+nb,'ball position',np.where(idx<4+nb,'shaft/housing velocity',np.where(idx<4+2*nb,'ball velocity','film force'))))
    u,c=np.unique(kind,return_counts=True)
    ball=np.where((idx>=2)&(idx<2+nb), idx-2, np.where((idx>=4+nb)&(idx<4+2*nb), idx-4-nb, -1))
    # where the limiting ball is: its angle from the load line
    th=k.info.get('theta0',0.0)+k.info['omega_c']*P['t']+2*np.pi*ball/nb
    ang=np.abs(np.degrees(np.angle(np.exp(1j*th))))[ball>=0]
    ev=np.asarray(i.events['t'])
    sel=np.zeros(len(P['t']),bool)
    j=np.searchsorted(ev,P['t'],side='right')-1; ok=j>=0; sel[ok]=(P['t'][ok]-ev[j[ok]])<=1e-3
    out['lubricated' if lub else 'dry']={'steps_per_s':len(idx)/0.5,'limiting':{a:int(b) for a,b in zip(u,c)},
      'ball_zone':{'|theta|<45':int(np.sum(ang<45)),'45-90':int(np.sum((ang>=45)&(ang<90))),'>=90':int(np.sum(ang>=90))},
      'share_within_1ms_after_event_pct':100*sel.mean(),'etf_per_s':int(P['etf'][-1])/0.5,'median_step_us':1e6*float(np.median(P['h']))}
    print(out)
json.dump(out, open('bench/steps_full.json','w'), indent=1)
