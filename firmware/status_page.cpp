#include "firmware/status_page.hpp"

namespace ftd::firmware {
namespace {

// mjpeg(img, url, onMissing): keeps `img` showing the stream at `url`. A part is
// "--boundary\r\nContent-Type: image/jpeg\r\nContent-Length: N\r\n\r\n" + N bytes + "\r\n".
// Reconnects when the stream ends, fails or sends nothing for 4 s (waiting 0.5 s, doubling to
// 5 s); a 404 calls onMissing (the preview is off) and tries again only every 30 s.
const char *const kStreamScript = R"JS(
window.ftdFrames={};window.ftdReconnects=0;
function mjpeg(img,url,onMissing){
 var id=img.id,ctrl=null,last=Date.now(),wait=500,busy=false,shown=null;
 window.ftdFrames[id]=0;
 function find(b,from){for(var i=from;i+3<b.length;i++){if(b[i]===13&&b[i+1]===10&&b[i+2]===13&&b[i+3]===10)return i;}return -1;}
 function show(bytes){var u=URL.createObjectURL(new Blob([bytes],{type:'image/jpeg'}));
  img.onload=function(){if(shown)URL.revokeObjectURL(shown);shown=u;};img.src=u;
  window.ftdFrames[id]++;last=Date.now();wait=500;}
 function again(delay){busy=false;setTimeout(connect,delay);}
 function connect(){
  if(busy)return;busy=true;ctrl=new AbortController();last=Date.now();
  fetch(url+'?t='+Date.now(),{cache:'no-store',signal:ctrl.signal}).then(function(r){
   if(r.status===404){if(onMissing)onMissing();again(30000);return;}
   if(!r.ok||!r.body)throw new Error('HTTP '+r.status);
   var reader=r.body.getReader(),buf=new Uint8Array(0);
   function pump(){return reader.read().then(function(x){
    if(x.done)throw new Error('stream ended');
    var nb=new Uint8Array(buf.length+x.value.length);nb.set(buf);nb.set(x.value,buf.length);buf=nb;
    while(true){var h=find(buf,0);if(h<0)break;
     var head=new TextDecoder().decode(buf.subarray(0,h));var m=/content-length:\s*(\d+)/i.exec(head);
     if(!m){buf=buf.subarray(h+4);continue;}
     var n=+m[1];if(buf.length<h+4+n)break;
     show(buf.slice(h+4,h+4+n));buf=buf.subarray(h+4+n);}
    if(buf.length>(8<<20))throw new Error('no picture in 8 MiB');
    return pump();});}
   return pump();
  }).catch(function(){if(!busy)return;window.ftdReconnects++;var d=wait;wait=Math.min(wait*2,5000);again(d);});
 }
 setInterval(function(){if(busy&&Date.now()-last>4000&&ctrl){ctrl.abort();}},1000);
 connect();
}
)JS";

}  // namespace

const std::string &statusPageHtml() {
    static const std::string kPage = std::string(R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ftd-puppet</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
*{box-sizing:border-box}
body{font-family:sans-serif;background:#1d1f21;color:#ddd;margin:0;padding:6px}
header{display:flex;flex-wrap:wrap;align-items:center;gap:4px 12px;margin-bottom:6px;font-size:14px}
header h1{font-size:16px;margin:0}
#state{font-size:16px;font-weight:bold;padding:2px 8px;border-radius:4px}
.driving{background:#2e7d32}.waiting{background:#555}.calibrating{background:#f9a825;color:#000}
.face_lost{background:#ef6c00}.source_lost{background:#c62828}.starting,.stopping{background:#1565c0}
.row{display:flex;gap:6px;align-items:flex-start}
.panel{background:#2a2d30;padding:4px;border-radius:6px;min-width:0}
.pics{display:flex;gap:6px;flex:0 1 auto;min-width:0}
.pic{flex:0 1 auto;min-width:0}
.pic img{display:block;max-width:100%;max-height:calc(100vh - 56px);width:auto;height:auto;background:#000}
.side{flex:1 1 200px;min-width:180px;max-height:calc(100vh - 48px);overflow:auto;font-size:12px}
table{border-collapse:collapse}td{padding:0 4px;white-space:nowrap}
.side table:first-child td+td{white-space:normal;word-break:break-all}
.bar{height:7px;background:#444;width:90px;position:relative}
.bar i{position:absolute;top:0;height:7px;background:#64b5f6}
.bar b{position:absolute;left:45px;top:0;width:1px;height:7px;background:#aaa}
summary{cursor:pointer;margin:2px 0}
#controls input,#controls select,#controls button{font-size:13px;margin:2px 0}
#controlResult{color:#fc6}
@media (max-width:600px){.row,.pics{flex-direction:column}.pics,.pic{width:100%}
 .pic img{width:100%;max-height:none}.side{max-height:none;width:100%}}
</style></head><body>
<header><h1>ftd-puppet</h1><span id="state" class="starting">starting</span>
 <span><span id="fps">-</span> fps</span><span>latency <span id="latency">-</span></span>
 <span>viewers <span id="viewers">-</span></span><span>up <span id="uptime">-</span></span>
 <span id="version"></span></header>
<div class="row">
 <div class="pics">
  <div class="panel pic"><img id="avatar" alt="avatar stream"></div>
  <div class="panel pic" id="previewPanel"><img id="preview" alt="camera preview (32 FPs)"></div>
 </div>
 <div class="panel side">
  <table>
   <tr><td>frames captured</td><td id="captured">-</td></tr>
   <tr><td>frames output</td><td id="output">-</td></tr>
   <tr><td>frames dropped</td><td id="dropped">-</td></tr>
   <tr><td>track / render ms</td><td id="stages">-</td></tr>
   <tr><td>source</td><td id="source">-</td></tr>
   <tr><td>model</td><td id="model">-</td></tr>
   <tr><td>target</td><td id="target">-</td></tr>
  </table>
  <details id="controls" style="display:none"><summary>operator controls</summary>
   <input id="token" type="password" placeholder="operator token" autocomplete="off"><br>
   <button onclick="control('recalibrate')">recalibrate the visitor</button>
   <button onclick="control('reload')">reload</button><br>
   <select id="targets"></select> <button onclick="control('target',document.getElementById('targets').value)">show this portrait</button>
   <div id="controlResult"></div>
  </details>
  <details open><summary>FAPs (FAPU, &plusmn;500)</summary><table id="faps"></table></details>
 </div>
</div>
<script>)HTML") + kStreamScript + R"HTML(
function bar(v){var x=Math.max(-1,Math.min(1,v/500))*45;var l=x<0?45+x:45;
 return '<div class="bar"><b></b><i style="left:'+l+'px;width:'+Math.abs(x)+'px"></i></div>';}
function text(id,v){document.getElementById(id).textContent=v;}
function base(p){return String(p||'-').split('/').pop();}
function shortUri(u){var m=/^([a-z0-9]+:)(.*)$/.exec(u||'');return m?m[1]+base(m[2].split('?')[0]):(u||'-');}
function hms(s){s=Math.floor(s);var h=Math.floor(s/3600),m=Math.floor(s/60)%60;return (h?h+'h ':'')+m+'m '+(s%60)+'s';}
var targetsShown='';
function update(){fetch('/status.json',{cache:'no-store'}).then(function(r){return r.json();}).then(function(s){
 var e=document.getElementById('state');e.textContent=s.state;e.className=s.state;
 text('fps',s.fps.toFixed(1));text('latency',s.latency_ms.toFixed(1)+' ms');
 text('captured',s.frames.captured);text('output',s.frames.output);text('dropped',s.frames.dropped);
 text('viewers',s.viewers);
 text('stages',s.stage_ms.track.toFixed(1)+' / '+s.stage_ms.render.toFixed(1));
 var a=s.about||{};text('uptime',hms(a.uptime_s||0));text('source',shortUri(a.source));document.getElementById('source').title=a.source||'';
 text('model',base(a.model));text('target',base(a.target));
 if(s.version)text('version','v'+s.version);
 var c=document.getElementById('controls');c.style.display=a.controls==='on'?'':'none';
 if(a.targets!==undefined&&a.targets!==targetsShown){targetsShown=a.targets;var sel=document.getElementById('targets');sel.innerHTML='';
  a.targets.split('\n').filter(Boolean).forEach(function(t){var o=document.createElement('option');o.textContent=t;if(t===base(a.target))o.selected=true;sel.appendChild(o);});}
 var h='';s.faps.forEach(function(f){h+='<tr><td>'+f.id+'</td><td>'+f.name+'</td><td>'+bar(f.value)+'</td><td>'+Math.round(f.value)+'</td></tr>';});
 document.getElementById('faps').innerHTML=h;}).catch(function(){
 var e=document.getElementById('state');e.textContent='offline';e.className='source_lost';});}
function control(action,body){
 var t=document.getElementById('token').value;
 fetch('/control/'+action,{method:'POST',headers:{'Authorization':'Bearer '+t},body:body||''}).then(function(r){
  return r.text().then(function(x){text('controlResult',r.status+': '+x);});}).catch(function(e){text('controlResult',String(e));});}
mjpeg(document.getElementById('avatar'),'/stream.mjpg');
mjpeg(document.getElementById('preview'),'/preview.mjpg',function(){document.getElementById('previewPanel').style.display='none';});
setInterval(update,500);update();
</script></body></html>
)HTML";
    return kPage;
}

const std::string &screenPageHtml() {
    static const std::string kPage = std::string(R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ftd-puppet</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>html,body{margin:0;height:100%;background:#000;overflow:hidden;cursor:none}
#avatar{display:block;width:100vw;height:100vh;object-fit:contain}</style></head><body>
<img id="avatar" alt="">
<script>)HTML") + kStreamScript + R"HTML(
mjpeg(document.getElementById('avatar'),'/stream.mjpg');
</script></body></html>
)HTML";
    return kPage;
}

}  // namespace ftd::firmware
