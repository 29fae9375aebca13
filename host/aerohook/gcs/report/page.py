"""The flight report as one self-contained HTML page: the data as JSON and a small
canvas plotter in the page itself (no network, no library to fetch). Panels share
one time axis: drag to zoom, wheel to zoom about the cursor, double-click to reset,
hover for the values at a time; events are lines across every panel and a list.
The page records what it drew (body data-panels, canvas data-points) and any script
error (body data-errors), which the browser test reads."""
from __future__ import annotations

import html
import json

_CSS = """
body{font:14px system-ui,sans-serif;margin:0 auto;max-width:1200px;padding:12px;color:#222}
h1{font-size:20px;margin:4px 0}.meta{color:#666;margin-bottom:8px}
.panel{margin:10px 0;border:1px solid #ddd;border-radius:6px;padding:6px}
.panel h2{font-size:15px;margin:2px 4px}.legend span{margin-right:12px;font-size:12px}
canvas{width:100%;height:200px;display:block;cursor:crosshair}
#readout{position:sticky;top:0;background:#fffc;padding:4px;font:12px monospace;min-height:16px;z-index:2}
table{border-collapse:collapse;font-size:12px}td{padding:2px 8px;border-bottom:1px solid #eee}
tr.ev{cursor:pointer}tr.ev:hover{background:#f4f4ff}
"""

_JS = r"""
(function(){
'use strict';
var errs=[];window.addEventListener('error',function(e){errs.push(String(e.message));document.body.dataset.errors=errs.length;});
var D=JSON.parse(document.getElementById('data').textContent);
var COL=['#1f77b4','#d62728','#2ca02c','#ff7f0e','#9467bd','#8c564b','#e377c2','#17becf'];
var EVC={text:'#999',failsafe:'#d62728',mode:'#2ca02c',arming:'#ff7f0e'};
var full=[0,Math.max(D.duration_s,1e-3)],view=full.slice(),hover=null,drag=null,canv=[];
function lower(a,x){var lo=0,hi=a.length;while(lo<hi){var m=(lo+hi)>>1;if(a[m]<x)lo=m+1;else hi=m;}return lo;}
function ticks(a,b,n){var s=(b-a)/n,p=Math.pow(10,Math.floor(Math.log10(s))),f=s/p;s=(f<1.5?1:f<3.5?2:f<7.5?5:10)*p;
 var out=[];for(var v=Math.ceil(a/s)*s;v<=b+1e-12;v+=s)out.push(+v.toFixed(10));return out;}
function draw(c){var P=c.panel,ctx=c.el.getContext('2d'),W=c.el.width,H=c.el.height,L=56,R=8,T=6,B=20;
 ctx.clearRect(0,0,W,H);var lo=Infinity,hi=-Infinity,pts=0;
 P.series.forEach(function(s){var i0=lower(s.t,view[0]),i1=lower(s.t,view[1]);for(var i=Math.max(0,i0-1);i<Math.min(s.t.length,i1+1);i++){var v=s.v[i];if(v<lo)lo=v;if(v>hi)hi=v;}});
 if(!isFinite(lo)){lo=0;hi=1;}if(hi-lo<1e-9){hi+=0.5;lo-=0.5;}var pad=(hi-lo)*0.05;lo-=pad;hi+=pad;
 var X=function(t){return L+(t-view[0])/(view[1]-view[0])*(W-L-R);},Y=function(v){return T+(hi-v)/(hi-lo)*(H-T-B);};
 ctx.strokeStyle='#eee';ctx.fillStyle='#666';ctx.font='11px sans-serif';ctx.lineWidth=1;
 ticks(lo,hi,4).forEach(function(v){var y=Y(v);ctx.beginPath();ctx.moveTo(L,y);ctx.lineTo(W-R,y);ctx.stroke();ctx.fillText(String(+v.toPrecision(4)),2,y+4);});
 ticks(view[0],view[1],8).forEach(function(t){var x=X(t);ctx.beginPath();ctx.moveTo(x,T);ctx.lineTo(x,H-B);ctx.stroke();ctx.fillText(t+' s',x-10,H-5);});
 D.events.forEach(function(e){if(e.t<view[0]||e.t>view[1])return;var x=X(e.t);ctx.strokeStyle=EVC[e.kind]||'#999';ctx.setLineDash([4,3]);ctx.beginPath();ctx.moveTo(x,T);ctx.lineTo(x,H-B);ctx.stroke();ctx.setLineDash([]);});
 ctx.save();ctx.beginPath();ctx.rect(L,T,W-L-R,H-T-B);ctx.clip();
 P.series.forEach(function(s,k){ctx.strokeStyle=COL[k%COL.length];ctx.lineWidth=1.3;ctx.beginPath();
  var i0=Math.max(0,lower(s.t,view[0])-1),i1=Math.min(s.t.length,lower(s.t,view[1])+1),step=Math.max(1,Math.floor((i1-i0)/(2*W)));
  for(var i=i0;i<i1;i+=step){var x=X(s.t[i]),y=Y(s.v[i]);if(i===i0)ctx.moveTo(x,y);else ctx.lineTo(x,y);pts++;}ctx.stroke();});
 ctx.restore();
 if(hover!==null){var hx=X(hover);ctx.strokeStyle='#000';ctx.beginPath();ctx.moveTo(hx,T);ctx.lineTo(hx,H-B);ctx.stroke();}
 if(drag&&drag.c===c.panel){ctx.fillStyle='rgba(30,100,255,0.15)';var a=X(drag.a),b=X(drag.b);ctx.fillRect(Math.min(a,b),T,Math.abs(b-a),H-T-B);}
 c.el.dataset.points=pts;c.X=X;c.L=L;c.R=R;}
function all(){canv.forEach(draw);}
function tAt(c,ev){var r=c.el.getBoundingClientRect(),x=(ev.clientX-r.left)*c.el.width/r.width;
 return view[0]+(x-c.L)/(c.el.width-c.L-c.R)*(view[1]-view[0]);}
function readout(t){var parts=['t = '+t.toFixed(3)+' s'];D.panels.forEach(function(P){P.series.forEach(function(s){var i=Math.min(s.t.length-1,lower(s.t,t));if(i>=0)parts.push(s.name+' '+(+s.v[i].toPrecision(5)));});});
 document.getElementById('readout').textContent=parts.join('  |  ');}
var root=document.getElementById('panels');
D.panels.forEach(function(P){var div=document.createElement('div');div.className='panel';
 var h=document.createElement('h2');h.textContent=P.title+(P.unit?' ['+P.unit+']':'');div.appendChild(h);
 var lg=document.createElement('div');lg.className='legend';P.series.forEach(function(s,k){var sp=document.createElement('span');sp.style.color=COL[k%COL.length];sp.textContent='\u25a0 '+s.name;lg.appendChild(sp);});div.appendChild(lg);
 var el=document.createElement('canvas');div.appendChild(el);root.appendChild(div);
 var c={panel:P,el:el};canv.push(c);
 el.addEventListener('mousemove',function(ev){var t=tAt(c,ev);hover=t;if(drag)drag.b=t;readout(t);all();});
 el.addEventListener('mouseleave',function(){hover=null;all();});
 el.addEventListener('mousedown',function(ev){var t=tAt(c,ev);drag={c:P,a:t,b:t};});
 el.addEventListener('mouseup',function(){if(drag&&Math.abs(drag.b-drag.a)>(view[1]-view[0])*0.005){view=[Math.min(drag.a,drag.b),Math.max(drag.a,drag.b)];}drag=null;all();});
 el.addEventListener('dblclick',function(){view=full.slice();all();});
 el.addEventListener('wheel',function(ev){ev.preventDefault();var t=tAt(c,ev),k=ev.deltaY>0?1.25:0.8;
  view=[Math.max(full[0],t-(t-view[0])*k),Math.min(full[1],t+(view[1]-t)*k)];all();},{passive:false});});
function size(){canv.forEach(function(c){c.el.width=Math.max(300,c.el.clientWidth);c.el.height=200;});all();}
window.addEventListener('resize',size);size();
var tb=document.getElementById('events');D.events.forEach(function(e){var tr=document.createElement('tr');tr.className='ev';
 [e.t.toFixed(3)+' s',e.kind,e.text].forEach(function(x){var td=document.createElement('td');td.textContent=x;tr.appendChild(td);});
 tr.addEventListener('click',function(){var w=(view[1]-view[0])/2;view=[Math.max(full[0],e.t-w),Math.min(full[1],e.t+w)];all();});tb.appendChild(tr);});
document.body.dataset.panels=canv.length;document.body.dataset.errors=errs.length;document.body.dataset.ready='1';
})();
"""


def render(data: dict) -> str:
    """The page for ``extract()``'s data."""
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    title = f"Flight report: {html.escape(data['source'])}"
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{title}</title><style>{_CSS}</style></head>"
            f"<body data-errors='0'><h1>{title}</h1><div class='meta'>{data['messages']} messages, "
            f"{data['duration_s']:.1f} s, {len(data['events'])} events. Drag to zoom, wheel to zoom, double-click "
            f"to reset; hover for values.</div><div id='readout'></div><div id='panels'></div>"
            f"<h2>Events</h2><table id='events'></table>"
            f"<script type='application/json' id='data'>{payload}</script><script>{_JS}</script></body></html>")
