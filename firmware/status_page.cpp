#include "firmware/status_page.hpp"

namespace ftd::firmware {

const std::string &statusPageHtml() {
    static const std::string kPage = R"HTML(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ftd-puppet</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{font-family:sans-serif;background:#1d1f21;color:#ddd;margin:16px}
h1{font-size:20px;margin:0 0 12px}
.row{display:flex;gap:16px;flex-wrap:wrap;align-items:flex-start}
.panel{background:#2a2d30;padding:10px;border-radius:6px}
img{display:block;max-width:480px;max-height:480px;background:#000}
#state{font-size:22px;font-weight:bold;padding:4px 10px;border-radius:4px;display:inline-block}
.driving{background:#2e7d32}.waiting{background:#555}.calibrating{background:#f9a825;color:#000}
.face_lost{background:#ef6c00}.source_lost{background:#c62828}.starting,.stopping{background:#1565c0}
table{border-collapse:collapse;font-size:13px}td{padding:1px 6px}
.bar{height:8px;background:#444;width:160px;position:relative}
.bar i{position:absolute;top:0;height:8px;background:#64b5f6}
.bar b{position:absolute;left:80px;top:0;width:1px;height:8px;background:#aaa}
</style></head><body>
<h1>ftd-puppet &mdash; facial texture driving</h1>
<div class="row">
 <div class="panel"><div>avatar</div><img id="avatar" src="/stream.mjpg" alt="avatar stream"></div>
 <div class="panel" id="previewPanel"><div>camera (32 FPs)</div><img id="preview" src="/preview.mjpg" alt="camera preview" onerror="document.getElementById('previewPanel').style.display='none'"></div>
 <div class="panel">
  <div>state: <span id="state" class="starting">starting</span></div>
  <table>
   <tr><td>fps</td><td id="fps">-</td></tr>
   <tr><td>latency</td><td id="latency">-</td></tr>
   <tr><td>frames captured</td><td id="captured">-</td></tr>
   <tr><td>frames output</td><td id="output">-</td></tr>
   <tr><td>frames dropped</td><td id="dropped">-</td></tr>
   <tr><td>viewers</td><td id="viewers">-</td></tr>
   <tr><td>track / render ms</td><td id="stages">-</td></tr>
  </table>
 </div>
 <div class="panel"><div>FAPs (FAPU, &plusmn;500)</div><table id="faps"></table></div>
</div>
<script>
function bar(v){var x=Math.max(-1,Math.min(1,v/500))*80;var l=x<0?80+x:80;
 return '<div class="bar"><b></b><i style="left:'+l+'px;width:'+Math.abs(x)+'px"></i></div>';}
function update(){fetch('/status.json',{cache:'no-store'}).then(function(r){return r.json();}).then(function(s){
 var e=document.getElementById('state');e.textContent=s.state;e.className=s.state;
 document.getElementById('fps').textContent=s.fps.toFixed(1);
 document.getElementById('latency').textContent=s.latency_ms.toFixed(1)+' ms';
 document.getElementById('captured').textContent=s.frames.captured;
 document.getElementById('output').textContent=s.frames.output;
 document.getElementById('dropped').textContent=s.frames.dropped;
 document.getElementById('viewers').textContent=s.viewers;
 document.getElementById('stages').textContent=s.stage_ms.track.toFixed(1)+' / '+s.stage_ms.render.toFixed(1);
 var h='';s.faps.forEach(function(f){h+='<tr><td>'+f.id+'</td><td>'+f.name+'</td><td>'+bar(f.value)+'</td><td>'+Math.round(f.value)+'</td></tr>';});
 document.getElementById('faps').innerHTML=h;}).catch(function(){
 var e=document.getElementById('state');e.textContent='offline';e.className='source_lost';});}
setInterval(update,500);update();
</script></body></html>
)HTML";
    return kPage;
}

}  // namespace ftd::firmware
